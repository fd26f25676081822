//! Chatter control for the rigid plates: slave nodes that flip in and out of contact from
//! one Newton iterate to the next are held in contact until the iterates converge.
//!
//! A node-to-plane penalty is semismooth: where a node's gap changes sign between iterates
//! the tangent that made the step was the wrong one for it, and a node that grazes the plate
//! (the bulge of a compressed breast rolling onto a paddle) can be pushed out by one step and
//! pulled back in by the next, the residual jumping up each time (measured on the NiftySim
//! breast with MINI: relative residuals of `4e-3, 1.3e-2, 8e-4, 1.4e-2, ...` in an increment
//! of 0.2 % of the load path, which the stall rule then gives up).
//!
//! The strategy, an active-set stabilization (the set of nodes in contact is frozen where it
//! oscillates, and checked once the iterates have converged):
//!
//! 1. After every accepted iterate each slave's status (`g < 0`: in contact) is compared
//!    with the last one. A node that has changed status [`CHATTER_FLIPS`] times in the
//!    increment and is in contact past the smoothing band is **held** (holding only at
//!    iterates whose residual rose was tried: MINI on the NiftySim breast then crawled from
//!    t = 0.5 on again): its law becomes
//!    [`held_penalty_law`](crate::rigid_plate::held_penalty_law), which is the same there
//!    (so the residual and tangent of the current iterate stay valid) but keeps pulling
//!    the node to the plane if it leaves it. With the set of nodes in contact fixed, Newton
//!    converges quadratically.
//! 2. When the iterates have converged, the held nodes whose gap is on the pulling side
//!    (`g > −ε`, where the plate's own law pushes nothing) are **released** and the
//!    iteration continues from the re-evaluated residual, unless their pull (the residual
//!    the plate's law would leave) is within the tolerance itself, `residual_tol` times the
//!    force scale. A held node in compression is where the plate's law puts it anyway.
//! 3. A released node that comes back into contact is a node whose equilibrium lies on the
//!    plane itself, at the kink of the sharp law, where Newton's iterates cycle between
//!    the two sides (measured on the same breast: `3.39e-5, 3.05e-5, 3.39e-5, ...` after
//!    one release). It is held again at once, and the increment converges with it held when
//!    the pull of all such nodes is within the loose tolerance, `sqrt(residual_tol)` times the
//!    force scale (as the displacement test takes the residual,
//!    [`displacement_converged`](super::rules::displacement_converged)); otherwise they are
//!    let go for good.
//!
//! So the answer is that of the plate's own law, to within that pull on nodes that sit on
//! the plane.

use super::rules::CHATTER_FLIPS;
use crate::rigid_plate::held_penalty_law;
use crate::system::PlateGap;

/// The contact statuses of an increment's iterates and the holds they have led to.
#[derive(Debug, Default)]
pub struct ChatterControl {
    /// Per slave (the order of [`crate::system::System::plate_gaps`]): in contact at the last
    /// iterate, its status changes so far, held now, times held (at most 2).
    in_contact: Vec<bool>,
    flips: Vec<u8>,
    held: Vec<bool>,
    holds: Vec<u8>,
    /// Scratch for the gaps of the current iterate.
    pub gaps: Vec<PlateGap>,
}

impl ChatterControl {
    /// A new increment from the iterate whose gaps are in `self.gaps`: no holds, no flips.
    pub fn start(&mut self) {
        let n = self.gaps.len();
        self.in_contact.clear();
        self.in_contact
            .extend(self.gaps.iter().map(|g| g.gap_mm < 0.0));
        self.held.clear();
        self.held.resize(n, false);
        for v in [&mut self.flips, &mut self.holds] {
            v.clear();
            v.resize(n, 0);
        }
    }

    /// The next accepted iterate, its gaps in `self.gaps`: counts the status changes and holds
    /// the nodes in contact past the band that chatter (or, released once, are back in).
    /// Returns whether a node was newly held (the holds to pass on to
    /// [`crate::system::System::hold_plate_contacts`]: [`Self::held`]).
    pub fn observe(&mut self) -> bool {
        let mut newly = false;
        for (i, g) in self.gaps.iter().enumerate() {
            let now = g.gap_mm < 0.0;
            if now != self.in_contact[i] {
                self.flips[i] = self.flips[i].saturating_add(1);
                self.in_contact[i] = now;
            }
            let chatters = match self.holds[i] {
                0 => self.flips[i] >= CHATTER_FLIPS,
                1 => true,
                _ => false,
            };
            if !self.held[i] && chatters && now && g.gap_mm <= -g.band_mm {
                self.held[i] = true;
                self.holds[i] += 1;
                newly = true;
            }
        }
        newly
    }

    /// At a converged iterate, its gaps in `self.gaps`: the held nodes on the pulling side
    /// of the law (`g > −ε`) stay held when their pull (mN, 2-norm) is within `tolerance`;
    /// otherwise those held for the first time are released. Those held the second time stay
    /// held when nothing else was released and their pull is within `loose`, and are released
    /// for good otherwise. Returns how many were released (0: the iterate stands).
    pub fn release_pulled(&mut self, tolerance: f64, loose: f64) -> usize {
        let pulling = |g: &PlateGap| g.gap_mm > -g.band_mm;
        let pull = |g: &PlateGap| held_penalty_law(g.gap_mm, g.penalty_mn_per_mm, g.band_mm).1;
        let (mut all2, mut second2) = (0.0, 0.0);
        for (i, g) in self.gaps.iter().enumerate() {
            if self.held[i] && pulling(g) {
                all2 += pull(g).powi(2);
                if self.holds[i] > 1 {
                    second2 += pull(g).powi(2);
                }
            }
        }
        if f64::sqrt(all2) <= tolerance {
            return 0;
        }
        let mut first = 0;
        for (i, g) in self.gaps.iter().enumerate() {
            if self.held[i] && pulling(g) && self.holds[i] == 1 {
                self.held[i] = false;
                first += 1;
            }
        }
        if first > 0 || f64::sqrt(second2) <= loose {
            return first;
        }
        let mut count = 0;
        for (i, g) in self.gaps.iter().enumerate() {
            if self.held[i] && pulling(g) {
                self.held[i] = false;
                count += 1;
            }
        }
        count
    }

    /// Per slave: held in contact.
    pub fn held(&self) -> &[bool] {
        &self.held
    }

    /// How many slaves are held.
    pub fn held_count(&self) -> usize {
        self.held.iter().filter(|&&h| h).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gaps(c: &mut ChatterControl, g: &[f64]) {
        c.gaps = g
            .iter()
            .map(|&gap_mm| PlateGap {
                gap_mm,
                band_mm: 0.0,
                penalty_mn_per_mm: 10.0,
            })
            .collect();
    }

    /// A node that touches down once is left alone; one that goes in, out and in again is
    /// held; released once it converges on the pulling side; held again when it comes back,
    /// and then kept where its pull is small, let go for good where it is not.
    #[test]
    fn a_chattering_node_is_held_then_released_on_the_pulling_side() {
        let mut c = ChatterControl::default();
        gaps(&mut c, &[0.1, 0.1]);
        c.start();
        gaps(&mut c, &[-0.1, 0.1]);
        assert!(!c.observe());
        gaps(&mut c, &[-0.1, 0.05]);
        assert!(!c.observe());
        gaps(&mut c, &[0.2, -0.01]);
        assert!(!c.observe(), "the first node is out: not held");
        gaps(&mut c, &[-0.05, -0.02]);
        assert!(c.observe());
        assert_eq!(c.held(), &[true, false]);
        // converged with the held node in compression: nothing to release
        gaps(&mut c, &[-0.01, -0.02]);
        assert_eq!(c.release_pulled(0.001, 1.0), 0);
        // ... or pulled off the plate by 0.01 mN: kept within a tolerance of 0.02 mN,
        // released otherwise
        gaps(&mut c, &[0.001, -0.02]);
        assert_eq!(c.release_pulled(0.02, 1.0), 0);
        assert_eq!(c.release_pulled(0.001, 1.0), 1);
        assert_eq!(c.held_count(), 0);
        gaps(&mut c, &[0.002, -0.02]);
        assert!(!c.observe());
        // back in at once: held again, and kept at convergence with a pull of 0.01 mN
        gaps(&mut c, &[-0.002, -0.02]);
        assert!(c.observe());
        gaps(&mut c, &[0.001, -0.02]);
        assert_eq!(c.release_pulled(0.001, 0.02), 0);
        assert_eq!(c.held(), &[true, false]);
        // a pull of 0.1 mN is past the limit: let go for good
        gaps(&mut c, &[0.01, -0.02]);
        assert_eq!(c.release_pulled(0.001, 0.02), 1);
        for g in [-0.1, 0.1, -0.1] {
            gaps(&mut c, &[g, -0.02]);
            assert!(!c.observe(), "a node held twice is not held again");
        }
        // a new increment forgets
        c.start();
        assert_eq!(c.held_count(), 0);
    }

    /// Within the smoothing band a node is not held: the held law differs from the plate's
    /// there, so holding it would change the current residual.
    #[test]
    fn a_node_inside_the_band_is_not_held() {
        let mut c = ChatterControl::default();
        let set = |c: &mut ChatterControl, g: f64| {
            c.gaps = vec![PlateGap {
                gap_mm: g,
                band_mm: 0.1,
                penalty_mn_per_mm: 10.0,
            }]
        };
        set(&mut c, 0.1);
        c.start();
        for g in [-0.05, 0.1, -0.05] {
            set(&mut c, g);
            assert!(!c.observe());
        }
        set(&mut c, 0.1);
        c.observe();
        set(&mut c, -0.2);
        assert!(c.observe(), "past the band it is held");
    }
}
