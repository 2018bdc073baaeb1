//! Periodic sides: the box, minimum images of difference vectors, wrapping, and the ghost images that let the neighbour searches see across the sides.

use crate::error::{AnalysisError, Result};

/// The periodic extent of a specimen along each axis, as the engine's periodic sides
/// (`Scene::periodic`, `Simulation.periodic` in Python) give it.
///
/// `x = Some([lo, hi])` makes x periodic with length `L = hi - lo` [m] (a point at `x` and
/// its images at `x + n L` are the same particle); `None` leaves the axis open (walls or
/// free). The default has no periodic axis, and every analysis given it returns what it
/// returns without a box, bit for bit.
///
/// A box is valid when each interval is finite with `lo < hi` ([`PeriodicBox::validate`];
/// errors name the argument `periodic`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PeriodicBox {
    /// Periodic interval `[lo, hi)` along x [m], or `None`.
    pub x: Option<[f64; 2]>,
    /// Periodic interval `[lo, hi)` along y [m], or `None`.
    pub y: Option<[f64; 2]>,
}

impl PeriodicBox {
    /// A checked box (see [`PeriodicBox::validate`]).
    pub fn new(x: Option<[f64; 2]>, y: Option<[f64; 2]>) -> Result<Self> {
        let b = Self { x, y };
        b.validate()?;
        Ok(b)
    }

    /// Each interval finite with `lo < hi` and a finite length.
    pub fn validate(&self) -> Result<()> {
        for (name, axis) in [("x", self.x), ("y", self.y)] {
            if let Some([lo, hi]) = axis
                && !(lo.is_finite() && hi.is_finite() && hi > lo && (hi - lo).is_finite())
            {
                return Err(AnalysisError::InvalidParameter {
                    argument: "periodic",
                    reason: format!("the {name} interval [{lo}, {hi}] must be finite with lo < hi"),
                });
            }
        }
        Ok(())
    }

    /// True when at least one axis is periodic.
    pub fn is_periodic(&self) -> bool {
        self.x.is_some() || self.y.is_some()
    }

    /// The interval of axis `k` (0 = x, 1 = y).
    #[inline]
    pub fn axis(&self, k: usize) -> Option<[f64; 2]> {
        if k == 0 { self.x } else { self.y }
    }

    /// Periodic length of each axis [m], `None` for an open one.
    pub fn lengths(&self) -> [Option<f64>; 2] {
        [self.x.map(|[a, b]| b - a), self.y.map(|[a, b]| b - a)]
    }

    /// Shortest periodic length [m] (`+inf` without a periodic axis).
    pub(crate) fn min_length(&self) -> f64 {
        self.lengths()
            .iter()
            .flatten()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// The minimum image of a difference vector `d` [m]: on each periodic axis
    /// `d - L round(d / L)`, so `|d_k| <= L_k / 2` (half a length exactly rounds away from
    /// zero, to `-L/2` for `+L/2`); open axes are left alone. A component already shorter
    /// than half a length comes back bit for bit, so branch vectors inside the box are
    /// the same numbers with or without a box.
    #[inline]
    pub fn minimum_image(&self, d: [f64; 2]) -> [f64; 2] {
        let mut out = d;
        for (k, v) in out.iter_mut().enumerate() {
            if let Some([lo, hi]) = self.axis(k) {
                let l = hi - lo;
                let n = (*v / l).round();
                if n != 0.0 {
                    *v -= n * l;
                }
            }
        }
        out
    }

    /// `minimum_image(b - a)`: the vector from `a` to the nearest image of `b` [m].
    #[inline]
    pub fn delta(&self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        self.minimum_image([b[0] - a[0], b[1] - a[1]])
    }

    /// The image of `x` inside the box, `[lo, hi)` on each periodic axis; a coordinate
    /// already inside is returned unchanged (bit for bit).
    #[inline]
    pub fn wrap(&self, x: [f64; 2]) -> [f64; 2] {
        let mut out = x;
        for (k, v) in out.iter_mut().enumerate() {
            if let Some([lo, hi]) = self.axis(k)
                && !(*v >= lo && *v < hi)
            {
                let l = hi - lo;
                let w = lo + (*v - lo).rem_euclid(l);
                // Rounding can land on `hi` itself, which is `lo`'s image.
                *v = if w < hi { w } else { lo };
            }
        }
        out
    }
}

/// A point set padded with its periodic images near the box, for neighbour searches that
/// must see across the sides (freud's approach): slot order is particle by particle —
/// the wrapped particle, then its images — so slot order is index order, and ties broken
/// by the smaller slot are broken by the smaller particle index.
pub(crate) struct Padded {
    /// Positions of every slot [m].
    pub points: Vec<[f64; 2]>,
    /// Particle of each slot.
    pub source: Vec<usize>,
    /// Slot of each particle's own (wrapped) position.
    pub home: Vec<usize>,
}

impl Padded {
    /// `positions` wrapped into the box, plus every image (shifts of -1, 0, +1 box length
    /// per periodic axis) lying within `cutoff` [m] of the box on each periodic axis, with
    /// a slack of 1e-9 of the cutoff so that rounding never drops an image the caller's
    /// `distance <= cutoff` test would count. Needs `cutoff <= min length` (one shift per
    /// axis is then enough).
    pub(crate) fn new(positions: &[[f64; 2]], periodic: &PeriodicBox, cutoff: f64) -> Self {
        let reach = cutoff * (1.0 + 1e-9);
        let shifts = |k: usize| -> Vec<f64> {
            match periodic.axis(k) {
                Some([lo, hi]) => vec![0.0, -(hi - lo), hi - lo],
                None => vec![0.0],
            }
        };
        let (sx, sy) = (shifts(0), shifts(1));
        let inside = |k: usize, v: f64| match periodic.axis(k) {
            Some([lo, hi]) => v >= lo - reach && v <= hi + reach,
            None => true,
        };
        let n = positions.len();
        let mut points = Vec::with_capacity(n + n / 4);
        let mut source = Vec::with_capacity(n + n / 4);
        let mut home = Vec::with_capacity(n);
        for (i, &x) in positions.iter().enumerate() {
            let w = periodic.wrap(x);
            home.push(points.len());
            points.push(w);
            source.push(i);
            for &dy in &sy {
                for &dx in &sx {
                    if dx == 0.0 && dy == 0.0 {
                        continue;
                    }
                    let g = [w[0] + dx, w[1] + dy];
                    if inside(0, g[0]) && inside(1, g[1]) {
                        points.push(g);
                        source.push(i);
                    }
                }
            }
        }
        Self {
            points,
            source,
            home,
        }
    }
}

/// A first cutoff [m] for a padded neighbour search of `k` neighbours: twice the radius of
/// the disk that holds `k + 1` points at the mean density of the box (open axes span the
/// points' extent), capped at the shortest periodic length.
pub(crate) fn initial_cutoff(positions: &[[f64; 2]], periodic: &PeriodicBox, k: usize) -> f64 {
    let (lo, hi) = crate::geometry::bounding_box(positions);
    let extent = |a: usize| match periodic.axis(a) {
        Some([l, h]) => h - l,
        None => hi[a] - lo[a],
    };
    let (wx, wy) = (extent(0), extent(1));
    let n = positions.len().max(1) as f64;
    let area = if wx > 0.0 && wy > 0.0 {
        wx * wy
    } else {
        wx.max(wy).powi(2)
    };
    let c = 2.0 * (area * (k as f64 + 1.0) / (std::f64::consts::PI * n)).sqrt();
    let cap = periodic.min_length();
    if c > 0.0 && c.is_finite() {
        c.min(cap)
    } else {
        cap
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_and_wrap() {
        let b = PeriodicBox::new(Some([0.0, 0.1]), None).unwrap();
        let d = b.minimum_image([0.09, 5.0]);
        assert!((d[0] + 0.01).abs() < 1e-16 && d[1] == 5.0);
        // Inside half a length: the same bits.
        assert_eq!(b.minimum_image([0.0499, -0.3]), [0.0499, -0.3]);
        assert_eq!(b.minimum_image([-0.0499, 0.0]), [-0.0499, 0.0]);
        // Several lengths away.
        assert!((b.minimum_image([0.33, 0.0])[0] - 0.03).abs() < 1e-15);
        assert_eq!(b.wrap([0.05, 7.0]), [0.05, 7.0]);
        assert!((b.wrap([0.13, 0.0])[0] - 0.03).abs() < 1e-16);
        assert!((b.wrap([-0.02, 0.0])[0] - 0.08).abs() < 1e-16);
        assert_eq!(b.wrap([0.1, 0.0])[0], 0.0);
        assert!(b.wrap([-1e-30, 0.0])[0] < 0.1);
        assert_eq!(
            PeriodicBox::default().minimum_image([3.0, -4.0]),
            [3.0, -4.0]
        );
    }

    #[test]
    fn invalid_boxes_name_the_argument() {
        for bad in [
            PeriodicBox {
                x: Some([1.0, 1.0]),
                y: None,
            },
            PeriodicBox {
                x: None,
                y: Some([0.0, f64::NAN]),
            },
            PeriodicBox {
                x: Some([-f64::MAX, f64::MAX]),
                y: None,
            },
        ] {
            assert!(matches!(
                bad.validate(),
                Err(AnalysisError::InvalidParameter {
                    argument: "periodic",
                    ..
                })
            ));
        }
    }

    #[test]
    fn padding_keeps_slot_order_by_particle() {
        let b = PeriodicBox::new(Some([0.0, 1.0]), Some([0.0, 1.0])).unwrap();
        let p = Padded::new(&[[0.05, 0.5], [0.5, 0.5], [0.95, 0.97]], &b, 0.1);
        // Particle 0 gets one image (x + 1), particle 1 none, particle 2 three.
        assert_eq!(p.source, vec![0, 0, 1, 2, 2, 2, 2]);
        assert_eq!(p.home, vec![0, 2, 3]);
        assert_eq!(p.points[0], [0.05, 0.5]);
        assert_eq!(p.points[3], [0.95, 0.97]);
        assert!((p.points[1][0] - 1.05).abs() < 1e-15);
    }
}
