//! The torso (body) frame of a lean trial and the nipple trajectories in it.
//!
//! The frame is built from the three torso markers of Eqs. 3–4: origin L1 (the midpoint of
//! LPSIS and RPSIS), x from RPSIS to LPSIS (the subject's left), y towards T7 orthogonal to x
//! (up the back line), z = x × y (front): the axes of the mesh in the scan posture. In this
//! frame the rigid lean of the torso is removed, so what is left of a nipple's motion is the
//! breast's own deformation; the motion-capture laboratory and the scan need not share a
//! frame, only the landmarks.
//!
//! The measured trajectory is the body-frame position of each nipple marker, smoothed by the
//! same centred moving average as the angle (Eq. 18), minus its mean over the standing
//! frames. The simulated one is the nipple node mapped by the same construction on the
//! model's torso (the scan landmarks rotated by the drive about the lean axis), minus its
//! value at the start of the drive.

use super::trace_processing::{moving_average_centred, LeanTracks};
use nalgebra::{Matrix3, Vector3};

/// Rows: the body x (left), y (up the back) and z (front) axes in the frame of the markers.
pub fn torso_axes(lpsis: [f64; 3], rpsis: [f64; 3], t7: [f64; 3]) -> Matrix3<f64> {
    let (l, r, t) = (
        Vector3::from(lpsis),
        Vector3::from(rpsis),
        Vector3::from(t7),
    );
    let ex = (l - r).normalize();
    let back = t - 0.5 * (l + r);
    let ey = (back - ex * ex.dot(&back)).normalize();
    let ez = ex.cross(&ey);
    Matrix3::from_rows(&[ex.transpose(), ey.transpose(), ez.transpose()])
}

/// Body-frame coordinates of `p`: `axes (p - L1)`.
pub fn body_coordinates(axes: &Matrix3<f64>, l1: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    (axes * (Vector3::from(p) - Vector3::from(l1))).into()
}

/// Both nipples' displacement in the body frame (left x, y, z, right x, y, z; mm), one row
/// per frame of `tracks`, filtered with window `m` and relative to the mean over the first
/// `standing_frames` frames.
pub fn measured_nipple_displacements(
    tracks: &LeanTracks,
    m: usize,
    standing_frames: usize,
) -> Vec<[f64; 6]> {
    let n = tracks.lpsis.len();
    let mut cols = vec![vec![0.0; n]; 6];
    for i in 0..n {
        let axes = torso_axes(tracks.lpsis[i], tracks.rpsis[i], tracks.t7[i]);
        let l1: [f64; 3] = std::array::from_fn(|k| 0.5 * (tracks.lpsis[i][k] + tracks.rpsis[i][k]));
        let left = body_coordinates(&axes, l1, tracks.nipple_left[i]);
        let right = body_coordinates(&axes, l1, tracks.nipple_right[i]);
        for k in 0..3 {
            cols[k][i] = left[k];
            cols[3 + k][i] = right[k];
        }
    }
    let standing = standing_frames.clamp(1, n.max(1));
    let filtered: Vec<Vec<f64>> = cols
        .iter()
        .map(|c| {
            let f = moving_average_centred(c, m);
            let mean = f[..standing.min(f.len())].iter().sum::<f64>() / standing as f64;
            f.iter().map(|v| v - mean).collect()
        })
        .collect();
    (0..n)
        .map(|i| std::array::from_fn(|k| filtered[k][i]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mammasim_fe::dynamics::rotation_about;

    /// A rigidly rotated and translated torso with the nipples fixed to it: the body-frame
    /// displacement is zero, whatever the lab frame; a nipple moved 2 mm forward in the body
    /// frame shows exactly that.
    #[test]
    fn rigid_torso_motion_leaves_no_body_displacement() {
        let (lp, rp, t7) = (
            [80.0, -300.0, -60.0],
            [-80.0, -300.0, -60.0],
            [0.0, 150.0, -90.0],
        );
        let (nl, nr) = ([90.0, 0.0, 100.0], [-90.0, 0.0, 100.0]);
        let n = 40;
        let mut tracks = LeanTracks {
            lpsis: vec![],
            rpsis: vec![],
            t7: vec![],
            nipple_left: vec![],
            nipple_right: vec![],
        };
        let lab = rotation_about(Vector3::new(0.2, 1.0, 0.1).normalize(), 0.7);
        let shift = Vector3::new(1000.0, -20.0, 300.0);
        for i in 0..n {
            let r = rotation_about(Vector3::x(), 0.02 * i as f64);
            let to_lab =
                |p: [f64; 3]| -> [f64; 3] { (lab * (r * Vector3::from(p)) + shift).into() };
            let mut left = nl;
            if i >= 20 {
                left[2] += 2.0;
            }
            tracks.lpsis.push(to_lab(lp));
            tracks.rpsis.push(to_lab(rp));
            tracks.t7.push(to_lab(t7));
            tracks.nipple_left.push(to_lab(left));
            tracks.nipple_right.push(to_lab(nr));
        }
        let d = measured_nipple_displacements(&tracks, 1, 5);
        // the 2 mm move along the scan's z, in the back-line axes of the scan posture
        let moved = torso_axes(lp, rp, t7) * Vector3::new(0.0, 0.0, 2.0);
        assert!((moved.norm() - 2.0).abs() < 1e-12 && moved[1].abs() > 0.1);
        for (i, row) in d.iter().enumerate() {
            let expect = if i >= 20 { moved } else { Vector3::zeros() };
            for k in 0..3 {
                assert!((row[k] - expect[k]).abs() < 1e-9, "frame {i}: {row:?}");
                assert!(row[3 + k].abs() < 1e-9, "frame {i}: {row:?}");
            }
        }
    }

    #[test]
    fn axes_are_those_of_the_mesh_in_the_scan_posture() {
        let a = torso_axes(
            [80.0, -300.0, -60.0],
            [-80.0, -300.0, -60.0],
            [0.0, 150.0, -60.0],
        );
        assert!((a - Matrix3::identity()).abs().max() < 1e-12, "{a}");
    }
}
