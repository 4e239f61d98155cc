//! Regions of space that select lattice sites: boxes, spheres (discs in 2D), cylinders, and their
//! boolean combinations. Coordinates are in m; in 2D the z coordinate is 0 and ignored by the
//! 2D shapes.

/// A region of space (coordinates in m).
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// An axis-aligned box `min ≤ x < max` (half-open, so that adjacent boxes do not share sites).
    /// In 2D the z bounds are ignored.
    Cuboid {
        /// Lower corner (m).
        min: [f64; 3],
        /// Upper corner (m).
        max: [f64; 3],
    },
    /// A sphere; in 2D a disc (z ignored).
    Sphere {
        /// Centre (m).
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// A finite cylinder about `axis` (a unit vector) through `center`; in 2D, with axis z, a disc.
    Cylinder {
        /// Centre of the axis segment (m).
        center: [f64; 3],
        /// Axis direction (normalized on use).
        axis: [f64; 3],
        /// Radius (m).
        radius: f64,
        /// Half of the length along the axis (m); in 2D use `f64::INFINITY`.
        half_length: f64,
    },
    /// Points in either region.
    Union(Box<Region>, Box<Region>),
    /// Points in the first region and not in the second.
    Difference(Box<Region>, Box<Region>),
    /// Points in both regions.
    Intersection(Box<Region>, Box<Region>),
}

impl Region {
    /// A 2D rectangle `[x0, x1) × [y0, y1)` (m).
    pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Region::Cuboid {
            min: [x0, y0, f64::NEG_INFINITY],
            max: [x1, y1, f64::INFINITY],
        }
    }
    /// A 3D box `[min, max)` (m).
    pub fn cuboid(min: [f64; 3], max: [f64; 3]) -> Self {
        Region::Cuboid { min, max }
    }
    /// A disc (2D) or sphere (3D) of radius `r` (m).
    pub fn ball(center: [f64; 3], radius: f64) -> Self {
        Region::Sphere { center, radius }
    }
    /// Union with another region.
    pub fn union(self, other: Region) -> Self {
        Region::Union(Box::new(self), Box::new(other))
    }
    /// This region minus another.
    pub fn minus(self, other: Region) -> Self {
        Region::Difference(Box::new(self), Box::new(other))
    }
    /// Intersection with another region.
    pub fn intersect(self, other: Region) -> Self {
        Region::Intersection(Box::new(self), Box::new(other))
    }

    /// Whether the point `p` (m) lies in the region; `dim` is 2 or 3.
    pub fn contains(&self, p: [f64; 3], dim: usize) -> bool {
        match self {
            Region::Cuboid { min, max } => (0..dim).all(|k| p[k] >= min[k] && p[k] < max[k]),
            Region::Sphere { center, radius } => {
                let r2: f64 = (0..dim).map(|k| (p[k] - center[k]).powi(2)).sum();
                r2 <= radius * radius
            }
            Region::Cylinder {
                center,
                axis,
                radius,
                half_length,
            } => {
                let a = if dim == 2 { [0.0, 0.0, 1.0] } else { *axis };
                let an = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                let d = [p[0] - center[0], p[1] - center[1], p[2] - center[2]];
                let d = if dim == 2 { [d[0], d[1], 0.0] } else { d };
                let along = (d[0] * a[0] + d[1] * a[1] + d[2] * a[2]) / an;
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - along * along;
                along.abs() <= *half_length && r2 <= radius * radius
            }
            Region::Union(a, b) => a.contains(p, dim) || b.contains(p, dim),
            Region::Difference(a, b) => a.contains(p, dim) && !b.contains(p, dim),
            Region::Intersection(a, b) => a.contains(p, dim) && b.contains(p, dim),
        }
    }

    /// A bounding box `(min, max)` (m) of the region, `None` if unbounded.
    pub fn bounds(&self, dim: usize) -> Option<([f64; 3], [f64; 3])> {
        let clip = |mut b: ([f64; 3], [f64; 3])| {
            for k in dim..3 {
                b.0[k] = 0.0;
                b.1[k] = 0.0;
            }
            b
        };
        let b = match self {
            Region::Cuboid { min, max } => (*min, *max),
            Region::Sphere { center, radius } | Region::Cylinder { center, radius, .. } => {
                let r = match self {
                    Region::Cylinder { half_length, .. } if dim == 3 => radius.max(*half_length),
                    _ => *radius,
                };
                (
                    [center[0] - r, center[1] - r, center[2] - r],
                    [center[0] + r, center[1] + r, center[2] + r],
                )
            }
            Region::Union(a, b) => {
                let (a, b) = (a.bounds(dim)?, b.bounds(dim)?);
                (
                    [a.0[0].min(b.0[0]), a.0[1].min(b.0[1]), a.0[2].min(b.0[2])],
                    [a.1[0].max(b.1[0]), a.1[1].max(b.1[1]), a.1[2].max(b.1[2])],
                )
            }
            Region::Difference(a, _) => a.bounds(dim)?,
            Region::Intersection(a, b) => match (a.bounds(dim), b.bounds(dim)) {
                (Some(a), Some(b)) => (
                    [a.0[0].max(b.0[0]), a.0[1].max(b.0[1]), a.0[2].max(b.0[2])],
                    [a.1[0].min(b.1[0]), a.1[1].min(b.1[1]), a.1[2].min(b.1[2])],
                ),
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => return None,
            },
        };
        let b = clip(b);
        if (0..dim).all(|k| b.0[k].is_finite() && b.1[k].is_finite()) {
            Some(b)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn boolean_combinations() {
        let r = Region::cuboid([0.0; 3], [2.0; 3]).minus(Region::ball([1.0; 3], 0.5));
        assert!(r.contains([0.1, 0.1, 0.1], 3));
        assert!(!r.contains([1.0, 1.0, 1.0], 3));
        let u = Region::rect(0.0, 0.0, 1.0, 1.0).union(Region::rect(2.0, 0.0, 3.0, 1.0));
        assert!(u.contains([2.5, 0.5, 0.0], 2) && !u.contains([1.5, 0.5, 0.0], 2));
        let i = Region::rect(0.0, 0.0, 2.0, 2.0).intersect(Region::ball([2.0, 2.0, 0.0], 1.0));
        assert!(i.contains([1.5, 1.5, 0.0], 2) && !i.contains([0.5, 0.5, 0.0], 2));
        assert_eq!(i.bounds(2).unwrap().0, [1.0, 1.0, 0.0]);
    }
}
