//! The tensor file container of RGL's `.bsdf` files (and Mitsuba's `TensorFile`): named,
//! typed n-dimensional arrays.
//!
//! Layout (little endian): the 12 bytes `tensor_file\0`, the version (two bytes, 1 and 0),
//! the number of fields (u32), then per field its name (u16 length and UTF-8 bytes), its
//! rank (u16), its type (u8: 1 u8, 2 i8, 3 u16, 4 i16, 5 u32, 6 i32, 7 u64, 8 i64, 9 f16,
//! 10 f32, 11 f64), the offset of its data in the file (u64) and its shape (rank × u64). The
//! data follow, each field's at its offset (bbm writes them 8-byte aligned), x fastest.
//!
//! Reading checks every length against the file before it is used: a truncated or corrupt
//! file is an error naming what is wrong, never a read out of bounds or a huge allocation
//! (a field's size must fit in the file, so no allocation exceeds the file's length).

use std::collections::BTreeMap;

/// The 12-byte magic.
pub const MAGIC: &[u8; 12] = b"tensor_file\0";
/// Most fields a file may declare (RGL's have about a dozen).
const MAX_FIELDS: u32 = 1024;
/// Highest rank of a field.
const MAX_RANK: u16 = 16;

/// The element type of a field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DType {
    U8 = 1,
    I8,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
    F16,
    F32,
    F64,
}

impl DType {
    fn from_code(c: u8) -> Option<DType> {
        use DType::*;
        [U8, I8, U16, I16, U32, I32, U64, I64, F16, F32, F64]
            .get(usize::from(c).checked_sub(1)?)
            .copied()
    }
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DType::U8 | DType::I8 => 1,
            DType::U16 | DType::I16 | DType::F16 => 2,
            DType::U32 | DType::I32 | DType::F32 => 4,
            DType::U64 | DType::I64 | DType::F64 => 8,
        }
    }
}

/// One named array.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub dtype: DType,
    pub shape: Vec<usize>,
    /// The raw little-endian bytes (`shape` product × element size).
    pub bytes: Vec<u8>,
}

impl Field {
    /// An f32 field.
    pub fn f32(shape: Vec<usize>, values: &[f32]) -> Field {
        debug_assert_eq!(shape.iter().product::<usize>(), values.len());
        Field {
            dtype: DType::F32,
            shape,
            bytes: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        }
    }
    /// A u8 field of rank 1.
    pub fn u8(values: &[u8]) -> Field {
        Field {
            dtype: DType::U8,
            shape: vec![values.len()],
            bytes: values.to_vec(),
        }
    }
    /// The values of an f32 field.
    pub fn as_f32(&self) -> Option<Vec<f32>> {
        (self.dtype == DType::F32).then(|| {
            self.bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect()
        })
    }
}

/// A whole tensor file: its fields by name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TensorFile {
    pub fields: BTreeMap<String, Field>,
}

/// A bounds-checked reader over the file's bytes.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len());
        let end = end.ok_or_else(|| {
            format!(
                "truncated: the header ends at byte {} inside {what}",
                self.bytes.len()
            )
        })?;
        let s = &self.bytes[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, what)?);
        Ok(a)
    }
}

impl TensorFile {
    /// Parse a tensor file's bytes; the error says what is wrong (without the file's name).
    pub fn parse(bytes: &[u8]) -> Result<TensorFile, String> {
        let mut c = Cursor { bytes, pos: 0 };
        if c.take(12, "the magic").ok() != Some(&MAGIC[..]) {
            return Err("not a tensor file (it does not start with `tensor_file`)".into());
        }
        let version = c.array::<2>("the version")?;
        if version != [1, 0] {
            return Err(format!(
                "tensor file version {}.{}; only 1.0 is known",
                version[0], version[1]
            ));
        }
        let count = u32::from_le_bytes(c.array("the field count")?);
        if count > MAX_FIELDS {
            return Err(format!("{count} fields declared (at most {MAX_FIELDS})"));
        }
        let mut fields = BTreeMap::new();
        for _ in 0..count {
            let (name, field) = Self::parse_field(&mut c)?;
            if fields.insert(name.clone(), field).is_some() {
                return Err(format!("field `{name}` appears twice"));
            }
        }
        Ok(TensorFile { fields })
    }

    fn parse_field(c: &mut Cursor) -> Result<(String, Field), String> {
        let len = u16::from_le_bytes(c.array("a field name's length")?);
        let name = std::str::from_utf8(c.take(usize::from(len), "a field name")?)
            .map_err(|_| "a field name is not UTF-8".to_string())?
            .to_string();
        let shown = crate::text::quote(&name);
        let rank = u16::from_le_bytes(c.array("a field's rank")?);
        if rank > MAX_RANK {
            return Err(format!(
                "field `{shown}` has rank {rank} (at most {MAX_RANK})"
            ));
        }
        let code = c.array::<1>("a field's type")?[0];
        let dtype = DType::from_code(code)
            .ok_or_else(|| format!("field `{shown}` has the unknown type code {code}"))?;
        let offset = u64::from_le_bytes(c.array("a field's offset")?);
        let mut shape = Vec::with_capacity(usize::from(rank));
        let mut size = dtype.size() as u64;
        for _ in 0..rank {
            let n = u64::from_le_bytes(c.array("a field's shape")?);
            size = size.saturating_mul(n);
            shape.push(usize::try_from(n).unwrap_or(usize::MAX));
        }
        let total = c.bytes.len() as u64;
        if offset.checked_add(size).is_none_or(|end| end > total) {
            return Err(format!(
                "field `{shown}` ({size} bytes at offset {offset}) runs past the end of the \
                 file ({total} bytes): truncated or corrupt"
            ));
        }
        // In bounds, so both fit in usize.
        let bytes = c.bytes[offset as usize..(offset + size) as usize].to_vec();
        Ok((
            name,
            Field {
                dtype,
                shape,
                bytes,
            },
        ))
    }

    /// The file's bytes: the header, then every field's data 8-byte aligned (in name order).
    pub fn encode(&self) -> Vec<u8> {
        let header_len = 18
            + self
                .fields
                .iter()
                .map(|(n, f)| 2 + n.len() + 2 + 1 + 8 + 8 * f.shape.len())
                .sum::<usize>();
        let mut out = Vec::with_capacity(
            header_len
                + self
                    .fields
                    .values()
                    .map(|f| f.bytes.len() + 8)
                    .sum::<usize>(),
        );
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(self.fields.len() as u32).to_le_bytes());
        let mut offset = header_len;
        let mut offsets = vec![];
        for (name, f) in &self.fields {
            offset = offset.div_ceil(8) * 8;
            offsets.push(offset);
            out.extend_from_slice(&(name.len() as u16).to_le_bytes());
            out.extend_from_slice(name.as_bytes());
            out.extend_from_slice(&(f.shape.len() as u16).to_le_bytes());
            out.push(f.dtype as u8);
            out.extend_from_slice(&(offset as u64).to_le_bytes());
            for &n in &f.shape {
                out.extend_from_slice(&(n as u64).to_le_bytes());
            }
            offset += f.bytes.len();
        }
        for (f, off) in self.fields.values().zip(offsets) {
            out.resize(off, 0);
            out.extend_from_slice(&f.bytes);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> TensorFile {
        let mut t = TensorFile::default();
        t.fields.insert(
            "a".into(),
            Field::f32(vec![2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
        );
        t.fields.insert("desc".into(), Field::u8(b"hello"));
        t.fields.insert("z".into(), Field::f32(vec![1], &[7.5]));
        t
    }

    #[test]
    fn encode_and_parse_round_trip_with_aligned_data() {
        let t = sample();
        let bytes = t.encode();
        assert_eq!(TensorFile::parse(&bytes).unwrap(), t);
        // The layout of the header: magic, version, count, then the first field's name.
        assert_eq!(&bytes[..12], MAGIC);
        assert_eq!(&bytes[12..18], &[1, 0, 3, 0, 0, 0]);
        assert_eq!(&bytes[18..21], &[1, 0, b'a']);
    }

    #[test]
    fn every_truncation_is_an_error() {
        let bytes = sample().encode();
        for n in 0..bytes.len() {
            assert!(TensorFile::parse(&bytes[..n]).is_err(), "{n} bytes parsed");
        }
    }

    #[test]
    fn bad_headers_are_named() {
        let mut b = sample().encode();
        b[13] = 1;
        assert!(TensorFile::parse(&b).unwrap_err().contains("version 1.1"));
        let mut b = sample().encode();
        b[0] = b'x';
        assert!(TensorFile::parse(&b)
            .unwrap_err()
            .contains("not a tensor file"));
        let mut b = sample().encode();
        b[14..18].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(TensorFile::parse(&b)
            .unwrap_err()
            .contains("fields declared"));
        // The first field's type code (after the name "a" and the rank).
        let mut b = sample().encode();
        b[23] = 12;
        assert!(TensorFile::parse(&b)
            .unwrap_err()
            .contains("unknown type code 12"));
        // A shape that claims more data than the file has.
        let mut b = sample().encode();
        b[32..40].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(TensorFile::parse(&b)
            .unwrap_err()
            .contains("runs past the end"));
    }
}
