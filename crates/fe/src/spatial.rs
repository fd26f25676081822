//! The axis-aligned box of one indexed item (a tet, a triangle) in an R-tree ([`rstar`]): the
//! one box type the spatial searches share (embedding, contact candidates, closest points).

use rstar::{PointDistance, RTreeObject, AABB};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ItemBox {
    /// The item's index in its list.
    pub item: usize,
    pub lower: [f64; 3],
    pub upper: [f64; 3],
}

impl ItemBox {
    /// The box around `points`, grown by `margin` on every side.
    pub fn around(item: usize, points: &[[f64; 3]], margin: f64) -> Self {
        let mut lower = [f64::INFINITY; 3];
        let mut upper = [f64::NEG_INFINITY; 3];
        for p in points {
            for k in 0..3 {
                lower[k] = lower[k].min(p[k] - margin);
                upper[k] = upper[k].max(p[k] + margin);
            }
        }
        Self { item, lower, upper }
    }
}

impl RTreeObject for ItemBox {
    type Envelope = AABB<[f64; 3]>;

    fn envelope(&self) -> Self::Envelope {
        AABB::from_corners(self.lower, self.upper)
    }
}

impl PointDistance for ItemBox {
    /// Squared distance to the box (0 inside): a lower bound of the distance to the item.
    fn distance_2(&self, point: &[f64; 3]) -> f64 {
        self.envelope().distance_2(point)
    }
}
