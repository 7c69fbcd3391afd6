//! Statistics for the checks: the chi-square survival function (from the regularised
//! incomplete gamma function of [`crate::math::special`]), the normal quantile, the Sidak correction, and mean / standard-error
//! accumulators that merge deterministically.

use crate::math::special::{erfc, gamma_q};

/// P-value of a chi-square statistic: Pr(X ≥ chi2) for X ~ χ²(dof).
pub fn chi2_sf(chi2: f64, dof: f64) -> f64 {
    gamma_q(0.5 * dof, 0.5 * chi2)
}

/// Per-test significance so that `count` independent tests at that level have an overall
/// false-rejection probability of `alpha` (Šidák): 1 − (1 − α)^(1/count).
pub fn sidak(alpha: f64, count: usize) -> f64 {
    if count <= 1 {
        return alpha;
    }
    // -expm1(ln1p(-α)/n) is the accurate form of 1 − (1 − α)^(1/n).
    -((-alpha).ln_1p() / count as f64).exp_m1()
}

/// Standard normal cumulative distribution function.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// Standard normal quantile Φ⁻¹(p) for 0 < p < 1 (Acklam's rational approximation refined by
/// one Halley step: ~1e-15 relative).
pub fn normal_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let pl = 0.02425;
    let x = if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // Halley refinement.
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

/// Running mean and variance (Welford), mergeable (Chan et al.) so that chunk results can be
/// combined in a fixed order.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeanVar {
    pub n: f64,
    pub mean: f64,
    pub m2: f64,
}

impl MeanVar {
    #[inline]
    pub fn push(&mut self, x: f64) {
        self.n += 1.0;
        let d = x - self.mean;
        self.mean += d / self.n;
        self.m2 += d * (x - self.mean);
    }
    pub fn merge(&mut self, o: &MeanVar) {
        if o.n == 0.0 {
            return;
        }
        if self.n == 0.0 {
            *self = *o;
            return;
        }
        let n = self.n + o.n;
        let d = o.mean - self.mean;
        self.mean += d * o.n / n;
        self.m2 += o.m2 + d * d * self.n * o.n / n;
        self.n = n;
    }
    /// Sample variance (n − 1 denominator).
    pub fn variance(&self) -> f64 {
        if self.n > 1.0 {
            (self.m2 / (self.n - 1.0)).max(0.0)
        } else {
            0.0
        }
    }
    /// Standard error of the mean.
    pub fn std_error(&self) -> f64 {
        if self.n > 0.0 {
            (self.variance() / self.n).sqrt()
        } else {
            f64::INFINITY
        }
    }
}

/// Sums of one batch of values, shifted by the first value (so that a constant batch has an
/// exactly zero variance and large means do not cancel): cheaper than [`MeanVar::push`] (no
/// division per value), converted to a [`MeanVar`] per batch.
#[derive(Clone, Copy, Debug, Default)]
pub struct ShiftedSums {
    n: f64,
    shift: f64,
    s1: f64,
    s2: f64,
}

impl ShiftedSums {
    #[inline]
    pub fn push(&mut self, x: f64) {
        if self.n == 0.0 {
            self.shift = x;
        }
        let d = x - self.shift;
        self.n += 1.0;
        self.s1 += d;
        self.s2 += d * d;
    }
    pub fn mean_var(&self) -> MeanVar {
        if self.n == 0.0 {
            return MeanVar::default();
        }
        let m = self.s1 / self.n;
        MeanVar {
            n: self.n,
            mean: self.shift + m,
            m2: (self.s2 - self.s1 * m).max(0.0),
        }
    }
}

/// Three [`ShiftedSums`], one per RGB channel.
#[derive(Clone, Copy, Debug, Default)]
pub struct ShiftedSums3(pub [ShiftedSums; 3]);

impl ShiftedSums3 {
    #[inline]
    pub fn push(&mut self, x: [f64; 3]) {
        for (m, v) in self.0.iter_mut().zip(x) {
            m.push(v);
        }
    }
    /// The sums of a batch: the first value is the shift, the rest add without a branch.
    pub fn of(xs: impl IntoIterator<Item = [f64; 3]>) -> ShiftedSums3 {
        let mut xs = xs.into_iter();
        let Some(first) = xs.next() else {
            return ShiftedSums3::default();
        };
        let mut s = ShiftedSums3(first.map(|x| ShiftedSums {
            n: 1.0,
            shift: x,
            s1: 0.0,
            s2: 0.0,
        }));
        let mut n = 1.0;
        for x in xs {
            n += 1.0;
            for (m, v) in s.0.iter_mut().zip(x) {
                let d = v - m.shift;
                m.s1 += d;
                m.s2 += d * d;
            }
        }
        for m in &mut s.0 {
            m.n = n;
        }
        s
    }
    pub fn mean_var(&self) -> MeanVar3 {
        MeanVar3(self.0.map(|s| s.mean_var()))
    }
    /// The sums of the values times `k`.
    pub fn scaled(&self, k: f64) -> ShiftedSums3 {
        ShiftedSums3(self.0.map(|s| ShiftedSums {
            n: s.n,
            shift: s.shift * k,
            s1: s.s1 * k,
            s2: s.s2 * k * k,
        }))
    }
}

/// Three [`MeanVar`]s, one per RGB channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeanVar3(pub [MeanVar; 3]);

impl MeanVar3 {
    #[inline]
    pub fn push(&mut self, x: [f64; 3]) {
        for (m, v) in self.0.iter_mut().zip(x) {
            m.push(v);
        }
    }
    pub fn merge(&mut self, o: &MeanVar3) {
        for (m, v) in self.0.iter_mut().zip(&o.0) {
            m.merge(v);
        }
    }
    pub fn mean(&self) -> [f64; 3] {
        [self.0[0].mean, self.0[1].mean, self.0[2].mean]
    }
    pub fn std_error(&self) -> [f64; 3] {
        [
            self.0[0].std_error(),
            self.0[1].std_error(),
            self.0[2].std_error(),
        ]
    }
}

/// Pearson's chi-square statistic over cells of (observed, expected) counts, with the cells of
/// expected count below `min_expected` pooled in ascending order of expectation (the pbrt-v4 /
/// Mitsuba 3 rule). Cells with expected count ≤ `zero` are left out and their observed counts
/// returned separately.
#[derive(Clone, Debug, PartialEq)]
pub struct Pearson {
    pub chi2: f64,
    /// Cells after pooling minus one.
    pub dof: i64,
    /// Number of original cells of expectation below the threshold (all pooled).
    pub pooled_cells: usize,
    /// Cells of (essentially) zero expectation, and the samples observed in them.
    pub zero_cells: usize,
    pub zero_cell_samples: f64,
}

pub fn pearson(cells: &[(f64, f64)], min_expected: f64, zero: f64) -> Pearson {
    let mut idx: Vec<usize> = (0..cells.len()).collect();
    idx.sort_by(|&a, &b| cells[a].1.total_cmp(&cells[b].1).then(a.cmp(&b)));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(cells.len());
    let (mut po, mut pe, mut pn) = (0.0, 0.0, 0usize);
    let (mut zero_cells, mut zero_samples, mut pooled) = (0usize, 0.0, 0usize);
    for &i in &idx {
        let (o, e) = cells[i];
        if e <= zero {
            zero_cells += 1;
            zero_samples += o;
            continue;
        }
        if e < min_expected {
            pooled += 1;
        }
        if pn == 0 && e >= min_expected {
            out.push((o, e));
            continue;
        }
        po += o;
        pe += e;
        pn += 1;
        if pe >= min_expected {
            out.push((po, pe));
            po = 0.0;
            pe = 0.0;
            pn = 0;
        }
    }
    if pn > 0 {
        // Left-over low-expectation cells join the last emitted cell (or form one).
        if let Some(last) = out.last_mut() {
            last.0 += po;
            last.1 += pe;
        } else {
            out.push((po, pe));
        }
    }
    let chi2 = out.iter().map(|&(o, e)| (o - e) * (o - e) / e).sum();
    Pearson {
        chi2,
        dof: out.len() as i64 - 1,
        pooled_cells: pooled,
        zero_cells,
        zero_cell_samples: zero_samples,
    }
}

#[cfg(test)]
#[allow(clippy::excessive_precision)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-300)
    }

    #[test]
    fn chi2_survival_matches_tables() {
        // Critical values (mpmath): chi2.isf(0.05, 1), isf(0.01, 1), isf(0.05, 10), isf(0.01, 100).
        assert!(close(chi2_sf(3.841_458_820_694_124, 1.0), 0.05, 1e-10));
        assert!(close(chi2_sf(6.634_896_601_021_214, 1.0), 0.01, 1e-10));
        assert!(close(chi2_sf(18.307_038_053_275_147, 10.0), 0.05, 1e-10));
        assert!(close(chi2_sf(135.806_723_171_026_78, 100.0), 0.01, 1e-10));
        // Median of chi2(2) is 2 ln 2.
        assert!(close(chi2_sf(2.0 * 2f64.ln(), 2.0), 0.5, 1e-13));
        // Far tail: chi2.sf(400, 100) = Q(50, 200).
        assert!(close(
            chi2_sf(400.0, 100.0),
            1.692_797_995_885_708_8e-37,
            1e-10
        ));
    }

    #[test]
    fn sidak_and_normal_quantile() {
        assert!(close(sidak(0.01, 10), 1.0 - 0.99f64.powf(0.1), 1e-12));
        assert_eq!(sidak(0.05, 1), 0.05);
        assert!(close(normal_quantile(0.975), 1.959_963_984_540_054, 1e-13));
        assert!(close(normal_quantile(0.995), 2.575_829_303_548_901, 1e-13));
        assert!(close(normal_quantile(1e-10), -6.361_340_902_404_056, 1e-12));
        assert!(close(normal_cdf(1.0), 0.841_344_746_068_542_9, 1e-14));
    }

    #[test]
    fn mean_var_merges_like_one_pass() {
        let xs: Vec<f64> = (0..1000).map(|i| ((i * 37) % 101) as f64 * 0.1).collect();
        let mut all = MeanVar::default();
        xs.iter().for_each(|&x| all.push(x));
        let mut a = MeanVar::default();
        let mut b = MeanVar::default();
        xs[..333].iter().for_each(|&x| a.push(x));
        xs[333..].iter().for_each(|&x| b.push(x));
        a.merge(&b);
        assert!(close(a.mean, all.mean, 1e-13) && close(a.m2, all.m2, 1e-11));
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        assert!(close(all.variance(), var, 1e-12));
        assert!(close(all.std_error(), (var / n).sqrt(), 1e-12));
    }

    #[test]
    fn shifted_sums_agree_with_welford() {
        let xs: Vec<f64> = (0..5000)
            .map(|i| 1e6 + ((i * 37) % 101) as f64 * 0.1)
            .collect();
        let mut w = MeanVar::default();
        let mut s = ShiftedSums::default();
        for &x in &xs {
            w.push(x);
            s.push(x);
        }
        let m = s.mean_var();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let m2: f64 = xs.iter().map(|x| (x - mean).powi(2)).sum();
        assert!(
            close(m.mean, mean, 1e-15) && close(m.m2, m2, 1e-10),
            "{m:?}"
        );
        // (Welford's running update is less accurate here: its m2 is off by ~1e-8.)
        assert!(close(w.m2, m2, 1e-6), "{w:?}");
        let batch: Vec<[f64; 3]> = xs.iter().map(|&x| [x, 2.0 * x, 0.0]).collect();
        let b = ShiftedSums3::of(batch).scaled(0.5).mean_var();
        assert!(close(b.0[1].mean, mean, 1e-15) && close(b.0[1].m2, m2, 1e-10));
        assert_eq!(b.0[2].variance(), 0.0);
        let mut c = ShiftedSums::default();
        (0..10).for_each(|_| c.push(0.3));
        assert_eq!(c.mean_var().variance(), 0.0);
        assert_eq!(c.mean_var().mean, 0.3);
    }

    #[test]
    fn pearson_pools_low_cells_and_counts_dof() {
        // Sorted ascending, three cells of expectation 2 pool into one of 6 ≥ 5; the fourth
        // joins the next cell (10).
        let cells = [
            (10.0, 10.0),
            (2.0, 2.0),
            (3.0, 2.0),
            (1.0, 2.0),
            (2.0, 2.0),
            (0.0, 0.0),
            (4.0, 0.0),
            (20.0, 20.0),
        ];
        let p = pearson(&cells, 5.0, 1e-12);
        assert_eq!(p.zero_cells, 2);
        assert_eq!(p.zero_cell_samples, 4.0);
        assert_eq!(p.pooled_cells, 4);
        // Cells: (6, 6), (12, 12), (20, 20): dof 2, chi2 0.
        assert_eq!(p.dof, 2);
        assert!(p.chi2.abs() < 1e-15);
        let q = pearson(&[(15.0, 10.0), (5.0, 10.0)], 5.0, 0.0);
        assert!(close(q.chi2, 5.0, 1e-15) && q.dof == 1);
    }
}
