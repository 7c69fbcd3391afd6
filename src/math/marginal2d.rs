//! The marginal-conditional 2D warp of RGL's `.bsdf` files (Dupuy & Jakob 2018; the same
//! scheme as Mitsuba 3's `Marginal2D<Float, Dim, true>` and `powitacq`'s loader).
//!
//! A table of `nx × ny` density values on the corners of a regular grid over the unit square
//! is interpolated bilinearly. Sampling inverts the marginal CDF over rows, then the
//! conditional CDF over columns, both integrals of the bilinear interpolant (the trapezoid
//! rule, exact for it), so the density of the drawn points is the interpolant itself. The
//! table may depend on extra parameters (θ_i, φ_i, a channel): then it holds one slice per
//! node of each parameter's grid, and every value used (data and CDFs) is interpolated
//! linearly between the slices of the neighbouring nodes.
//!
//! Written in f64 from the file's f32 values (the reference works in f32; the differences
//! are of the order of f32 rounding).

/// Largest f32 below 1: the reference keeps samples within [1 − this, this].
const ONE_MINUS_EPSILON: f64 = 0.999_999_940_395_355_2;

/// Index `i` in [0, size − 2] with pred(i) true and pred(i + 1) false (by bisection; pred
/// must be monotone): the left end of the interpolation interval holding a value.
pub fn find_interval(size: usize, pred: impl Fn(usize) -> bool) -> usize {
    let (mut first, mut len) = (1usize, size.saturating_sub(2));
    while len > 0 {
        let half = len / 2;
        let middle = first + half;
        if pred(middle) {
            first = middle + 1;
            len -= half + 1;
        } else {
            len = half;
        }
    }
    (first - 1).min(size.saturating_sub(2))
}

/// The slices (offsets in slices) and weights that interpolate a parameterised table at
/// one parameter point: up to 2^dims corners.
#[derive(Clone, Debug)]
struct Corners {
    items: [(usize, f64); 8],
    len: usize,
}

/// A 2D warp over the unit square, optionally conditioned on up to three parameters.
#[derive(Clone, Debug)]
pub struct Marginal2D {
    nx: usize,
    ny: usize,
    /// Grid of each parameter (ascending).
    params: Vec<Vec<f64>>,
    /// Stride of each parameter, in slices (0 for a parameter with one node).
    strides: Vec<usize>,
    data: Vec<f64>,
    marginal_cdf: Vec<f64>,
    conditional_cdf: Vec<f64>,
    /// Whether the table is a density (normalised, with CDFs) or only interpolated.
    warp: bool,
}

impl Marginal2D {
    /// A warp over `data` (`slices × ny × nx`, x contiguous) with the parameter grids
    /// `params` (the first the slowest). `warp`: normalise every slice to a density and
    /// build the CDFs for sampling; otherwise the values are only interpolated (`eval`).
    /// Errors name what is wrong with the shape; a slice without energy samples nothing.
    pub fn new(
        (nx, ny): (usize, usize),
        data: &[f32],
        params: Vec<Vec<f64>>,
        warp: bool,
    ) -> Result<Self, String> {
        if nx < 2 || ny < 2 {
            return Err(format!("a {nx} × {ny} table (at least 2 × 2 is needed)"));
        }
        if params.len() > 3 {
            return Err(format!("{} parameters (at most 3)", params.len()));
        }
        let mut strides = vec![0; params.len()];
        let mut slices = 1usize;
        for (i, p) in params.iter().enumerate().rev() {
            if p.is_empty() {
                return Err("a parameter with no grid nodes".into());
            }
            if p.iter().any(|v| !v.is_finite()) || p.windows(2).any(|w| w[1] < w[0]) {
                return Err("a parameter grid that is not finite and ascending".into());
            }
            strides[i] = if p.len() > 1 { slices } else { 0 };
            slices = slices
                .checked_mul(p.len())
                .ok_or("too many parameter slices")?;
        }
        let n = nx * ny;
        if slices.checked_mul(n) != Some(data.len()) {
            return Err(format!(
                "{} values for {slices} slices of {nx} × {ny}",
                data.len()
            ));
        }
        let mut w = Marginal2D {
            nx,
            ny,
            params,
            strides,
            data: data.iter().map(|&v| v as f64).collect(),
            marginal_cdf: vec![],
            conditional_cdf: vec![],
            warp,
        };
        if warp {
            w.build_cdfs(slices);
        }
        Ok(w)
    }

    /// Per slice: the conditional CDF of each row, the marginal CDF over rows, and every
    /// value divided by the slice's total (a slice without energy stays 0).
    fn build_cdfs(&mut self, slices: usize) {
        let (nx, ny) = (self.nx, self.ny);
        self.marginal_cdf = vec![0.0; slices * ny];
        self.conditional_cdf = vec![0.0; slices * nx * ny];
        for s in 0..slices {
            let data = &mut self.data[s * nx * ny..(s + 1) * nx * ny];
            let cond = &mut self.conditional_cdf[s * nx * ny..(s + 1) * nx * ny];
            let marg = &mut self.marginal_cdf[s * ny..(s + 1) * ny];
            for y in 0..ny {
                let mut sum = 0.0;
                for x in 0..nx - 1 {
                    let i = y * nx + x;
                    sum += 0.5 * (data[i] + data[i + 1]);
                    cond[i + 1] = sum;
                }
            }
            let mut sum = 0.0;
            for y in 0..ny - 1 {
                sum += 0.5 * (cond[(y + 1) * nx - 1] + cond[(y + 2) * nx - 1]);
                marg[y + 1] = sum;
            }
            let norm = if sum > 0.0 && sum.is_finite() {
                1.0 / sum
            } else {
                0.0
            };
            for v in cond
                .iter_mut()
                .chain(marg.iter_mut())
                .chain(data.iter_mut())
            {
                *v *= norm;
            }
        }
    }

    /// The grid resolution (nx, ny).
    pub fn size(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// 1 / (area of a grid cell).
    fn inv_cell(&self) -> f64 {
        ((self.nx - 1) * (self.ny - 1)) as f64
    }

    fn corners(&self, param: &[f64]) -> Corners {
        let mut c = Corners {
            items: [(0, 0.0); 8],
            len: 1,
        };
        c.items[0] = (0, 1.0);
        for (d, grid) in self.params.iter().enumerate() {
            let p = param.get(d).copied().unwrap_or(0.0);
            let (base, w1) = if grid.len() == 1 {
                (0, 0.0)
            } else {
                let i = find_interval(grid.len(), |k| grid[k] <= p);
                let (p0, p1) = (grid[i], grid[i + 1]);
                let t = ((p - p0) / (p1 - p0)).clamp(0.0, 1.0);
                (i, if t.is_nan() { 0.0 } else { t })
            };
            let n = c.len;
            for k in 0..n {
                let (off, w) = c.items[k];
                let off = off + base * self.strides[d];
                c.items[k] = (off, w * (1.0 - w1));
                c.items[k + n] = (off + self.strides[d], w * w1);
            }
            c.len = 2 * n;
        }
        c
    }

    /// `table[index]` interpolated over the parameter corners (slices of `slice` values).
    #[inline]
    fn lookup(table: &[f64], c: &Corners, index: usize, slice: usize) -> f64 {
        c.items[..c.len]
            .iter()
            .map(|&(off, w)| {
                if w == 0.0 {
                    0.0
                } else {
                    w * table[index + off * slice]
                }
            })
            .sum()
    }

    /// The bilinear patch holding `pos` (grid units): its cell and the offset within it.
    fn cell(&self, pos: [f64; 2]) -> ([usize; 2], [f64; 2]) {
        let x = pos[0] * (self.nx - 1) as f64;
        let y = pos[1] * (self.ny - 1) as f64;
        // `as` saturates: negative and NaN go to 0.
        let cx = (x.max(0.0) as usize).min(self.nx - 2);
        let cy = (y.max(0.0) as usize).min(self.ny - 2);
        ([cx, cy], [x - cx as f64, y - cy as f64])
    }

    /// The interpolated value (a density when the table warps) at `pos` in the unit square.
    pub fn eval(&self, pos: [f64; 2], param: &[f64]) -> f64 {
        let c = self.corners(param);
        let ([cx, cy], [wx, wy]) = self.cell(pos);
        let n = self.nx * self.ny;
        let i = cx + cy * self.nx;
        let v = |k: usize| Self::lookup(&self.data, &c, i + k, n);
        let (v00, v10, v01, v11) = (v(0), v(1), v(self.nx), v(self.nx + 1));
        let value = (1.0 - wy) * ((1.0 - wx) * v00 + wx * v10) + wy * ((1.0 - wx) * v01 + wx * v11);
        if self.warp {
            value * self.inv_cell()
        } else {
            value
        }
    }

    /// Draw a point from the density (parameterised by `param`) with the uniform `u`:
    /// the point and its density. Non-finite for a slice without energy.
    pub fn sample(&self, u: [f64; 2], param: &[f64]) -> ([f64; 2], f64) {
        let lo = 1.0 - ONE_MINUS_EPSILON;
        let (mut sx, mut sy) = (
            u[0].clamp(lo, ONE_MINUS_EPSILON),
            u[1].clamp(lo, ONE_MINUS_EPSILON),
        );
        let (nx, ny) = (self.nx, self.ny);
        let c = self.corners(param);
        let n = nx * ny;
        let marginal = |k: usize| Self::lookup(&self.marginal_cdf, &c, k, ny);
        let cond = |k: usize| Self::lookup(&self.conditional_cdf, &c, k, n);
        let row = find_interval(ny, |k| marginal(k) < sy);
        sy -= marginal(row);
        let offset = row * nx;
        let (r0, r1) = (cond(offset + nx - 1), cond(offset + 2 * nx - 1));
        sy = solve_linear(r0, r1, sy);
        sx *= (1.0 - sy) * r0 + sy * r1;
        let at = |k: usize| (1.0 - sy) * cond(offset + k) + sy * cond(offset + nx + k);
        let col = find_interval(nx, |k| at(k) < sx);
        sx -= at(col);
        let i = offset + col;
        let v = |k: usize| Self::lookup(&self.data, &c, i + k, n);
        let c0 = (1.0 - sy) * v(0) + sy * v(nx);
        let c1 = (1.0 - sy) * v(1) + sy * v(nx + 1);
        sx = solve_linear(c0, c1, sx);
        let point = [
            (col as f64 + sx) / (nx - 1) as f64,
            (row as f64 + sy) / (ny - 1) as f64,
        ];
        (point, ((1.0 - sx) * c0 + sx * c1) * self.inv_cell())
    }

    /// The inverse of [`Marginal2D::sample`]: the uniform point that `sample` maps to `pos`,
    /// and the density at `pos`.
    pub fn invert(&self, pos: [f64; 2], param: &[f64]) -> ([f64; 2], f64) {
        let (nx, ny) = (self.nx, self.ny);
        let c = self.corners(param);
        let n = nx * ny;
        let ([cx, cy], [mut sx, mut sy]) = self.cell(pos);
        let i = cx + cy * nx;
        let v = |k: usize| Self::lookup(&self.data, &c, i + k, n);
        let cond = |k: usize| Self::lookup(&self.conditional_cdf, &c, k, n);
        let c0 = (1.0 - sy) * v(0) + sy * v(nx);
        let c1 = (1.0 - sy) * v(1) + sy * v(nx + 1);
        let pdf = (1.0 - sx) * c0 + sx * c1;
        sx *= c0 + 0.5 * sx * (c1 - c0);
        sx += (1.0 - sy) * cond(i) + sy * cond(i + nx);
        let offset = cy * nx;
        let (r0, r1) = (cond(offset + nx - 1), cond(offset + 2 * nx - 1));
        sx /= (1.0 - sy) * r0 + sy * r1;
        sy *= r0 + 0.5 * sy * (r1 - r0);
        sy += Self::lookup(&self.marginal_cdf, &c, cy, ny);
        ([sx, sy], pdf * self.inv_cell())
    }
}

/// The t ∈ [0, 1] at which the integral of the linear density a(1 − t) + b t from 0 reaches
/// `x` (the inverse of a trapezoid's CDF).
#[inline]
fn solve_linear(a: f64, b: f64, x: f64) -> f64 {
    if (a - b).abs() < 1e-4 * (a + b) {
        2.0 * x / (a + b)
    } else {
        (a - safe_sqrt(a * a - 2.0 * x * (a - b))) / (a - b)
    }
}

fn safe_sqrt(x: f64) -> f64 {
    x.max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Marginal2D {
        // A 3 × 4 table (nx = 3) over two values of one parameter.
        let data: Vec<f32> = (0..24).map(|k| 1.0 + ((k * 7) % 5) as f32).collect();
        Marginal2D::new((3, 4), &data, vec![vec![0.0, 1.0]], true).unwrap()
    }

    #[test]
    fn find_interval_brackets_and_clamps() {
        let g = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(find_interval(4, |k| g[k] <= 1.5), 1);
        assert_eq!(find_interval(4, |k| g[k] <= -1.0), 0);
        assert_eq!(find_interval(4, |k| g[k] <= 9.0), 2);
        assert_eq!(find_interval(2, |k| g[k] <= 9.0), 0);
    }

    #[test]
    fn invert_undoes_sample_and_densities_agree() {
        let w = table();
        for (k, p) in [0.0, 0.3, 1.0].into_iter().enumerate() {
            for j in 0..50 {
                let u = [
                    ((j as f64 + 0.5) * 0.618 + 0.1 * k as f64) % 1.0,
                    ((j as f64 + 0.5) * 0.377) % 1.0,
                ];
                let (x, pdf) = w.sample(u, &[p]);
                let (back, pdf2) = w.invert(x, &[p]);
                // Up to the reference's linear shortcut for near-constant rows (1e-4).
                assert!((back[0] - u[0]).abs() < 1e-4 && (back[1] - u[1]).abs() < 1e-4);
                assert!(
                    (pdf - pdf2).abs() < 1e-9 * pdf && (pdf - w.eval(x, &[p])).abs() < 1e-9 * pdf
                );
            }
        }
    }

    #[test]
    fn densities_integrate_to_one() {
        let w = table();
        let n = 400;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let p = [(i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64];
                sum += w.eval(p, &[0.4]);
            }
        }
        assert!(
            (sum / (n * n) as f64 - 1.0).abs() < 1e-4,
            "{}",
            sum / (n * n) as f64
        );
    }

    #[test]
    fn bad_shapes_are_errors() {
        assert!(Marginal2D::new((1, 4), &[0.0; 4], vec![], true).is_err());
        assert!(Marginal2D::new((2, 2), &[0.0; 5], vec![], true).is_err());
        assert!(Marginal2D::new((2, 2), &[0.0; 8], vec![vec![1.0, 0.0]], true).is_err());
        assert!(Marginal2D::new((2, 2), &[0.0; 8], vec![vec![0.0, f64::NAN]], true).is_err());
    }

    #[test]
    fn a_slice_without_energy_samples_nothing() {
        let w = Marginal2D::new((2, 2), &[0.0; 4], vec![], true).unwrap();
        assert_eq!(w.eval([0.5, 0.5], &[]), 0.0);
        assert!(!w.sample([0.5, 0.5], &[]).0[0].is_finite());
    }
}
