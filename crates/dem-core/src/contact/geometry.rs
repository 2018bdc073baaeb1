//! Where two bodies touch: the overlap, the normal and the effective radius of a
//! contact, computed once per pair evaluation and read by every sub-model.

/// A disk–disk contact's geometry. `b` is already shifted to the periodic image `a`
/// meets.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairGeometry {
    /// Centre of `b` minus centre of `a`, m.
    pub dx: [f64; 2],
    /// Centre distance, m.
    pub d: f64,
    /// Sum of the radii, m.
    pub rsum: f64,
    /// Whether the disks are apart (touching exactly counts as apart).
    pub apart: bool,
    /// Overlap `rsum - d`, m (negative when apart).
    pub delta: f64,
    /// Overlap over the smaller radius.
    pub ratio: f64,
    /// Effective radius `R* = r_a r_b / (r_a + r_b)`, m.
    pub rstar: f64,
    /// Unit normal from `a` to `b`; `+x` when the centres coincide, so every force
    /// stays finite.
    pub n: [f64; 2],
}

impl PairGeometry {
    /// The geometry of disks of radii `ra`, `rb` at `xa`, `xb`. Branch-free (the
    /// lane kernel computes it for pairs that are apart too) and in one fixed order of
    /// operations, so the scalar and lane kernels read the same bits.
    #[inline(always)]
    pub fn new(xa: [f64; 2], ra: f64, xb: [f64; 2], rb: f64) -> Self {
        let dx = [xb[0] - xa[0], xb[1] - xa[1]];
        let d2 = dx[0] * dx[0] + dx[1] * dx[1];
        let rsum = ra + rb;
        let apart = d2 >= rsum * rsum;
        let d = d2.sqrt();
        let ratio = (rsum - d) / ra.min(rb);
        let inv_d = 1.0 / d;
        let n = if d > 0.0 {
            [dx[0] * inv_d, dx[1] * inv_d]
        } else {
            [1.0, 0.0]
        };
        // `R*` as `ra * rb` first, so the result does not depend on which disk
        // comes first.
        let rstar = ra * rb / rsum;
        PairGeometry {
            dx,
            d,
            rsum,
            apart,
            delta: rsum - d,
            ratio,
            rstar,
            n,
        }
    }
}

/// The overlap of a disk of radius `r` at `x` with the wall through `p` of inward unit
/// normal `nw`, m (negative when apart); the wall contact's `R*` is `r`.
#[inline(always)]
pub(crate) fn wall_overlap(x: [f64; 2], r: f64, p: [f64; 2], nw: [f64; 2]) -> f64 {
    r - ((x[0] - p[0]) * nw[0] + (x[1] - p[1]) * nw[1])
}
