//! Quadrature on the reference tetrahedron in barycentric coordinates.

/// The symmetric 4-point rule, exact for polynomials of degree 2 (Hammer, Marlowe and Stroud);
/// the Herrmann element of seed 002 §2 is integrated with it. Weights sum to 1 (multiply by the
/// element volume).
pub const TET4_POINTS: [[f64; 4]; 4] = {
    const A: f64 = 0.585_410_196_624_968_5;
    const B: f64 = 0.138_196_601_125_010_5;
    [[A, B, B, B], [B, A, B, B], [B, B, A, B], [B, B, B, A]]
};
pub const TET4_WEIGHTS: [f64; 4] = [0.25; 4];

/// Exact integral of the cubic bubble `256 L1 L2 L3 L4` over a tet, divided by its volume:
/// `256 * 3! * 1 / 7! = 32 / 105`.
pub const BUBBLE_MEAN: f64 = 32.0 / 105.0;

/// Dunavant's 6-point rule on the reference triangle, exact to degree 4: barycentric points
/// and weights summing to 1 (multiply by the area).
pub const TRI6_POINTS: [[f64; 3]; 6] = {
    const A: f64 = 0.445_948_490_915_965;
    const B: f64 = 0.108_103_018_168_070;
    const C: f64 = 0.091_576_213_509_771;
    const D: f64 = 0.816_847_572_980_459;
    [
        [A, A, B],
        [A, B, A],
        [B, A, A],
        [C, C, D],
        [C, D, C],
        [D, C, C],
    ]
};
pub const TRI6_WEIGHTS: [f64; 6] = {
    const W1: f64 = 0.223_381_589_678_011;
    const W2: f64 = 0.109_951_743_655_322;
    [W1, W1, W1, W2, W2, W2]
};

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact: integral over the tet of L1^a L2^b L3^c L4^d / V = 3! a! b! c! d! / (a+b+c+d+3)!
    fn exact(p: [u32; 4]) -> f64 {
        let f = |n: u32| (1..=n).map(|k| k as f64).product::<f64>();
        6.0 * p.iter().map(|&k| f(k)).product::<f64>() / f(p.iter().sum::<u32>() + 3)
    }

    #[test]
    fn four_point_rule_is_exact_to_degree_two() {
        for p in [
            [0, 0, 0, 0],
            [1, 0, 0, 0],
            [2, 0, 0, 0],
            [1, 1, 0, 0],
            [0, 1, 0, 1],
        ] {
            let q: f64 = TET4_POINTS
                .iter()
                .zip(TET4_WEIGHTS)
                .map(|(l, w)| w * (0..4).map(|i| l[i].powi(p[i] as i32)).product::<f64>())
                .sum();
            assert!((q - exact(p)).abs() < 1e-14, "{p:?}");
        }
        assert!((256.0 * exact([1, 1, 1, 1]) - BUBBLE_MEAN).abs() < 1e-15);
    }

    #[test]
    fn triangle_rule_is_exact_to_degree_four() {
        // integral over the triangle of L1^a L2^b L3^c / A = 2 a! b! c! / (a+b+c+2)!
        let f = |n: u32| (1..=n).map(|k| k as f64).product::<f64>();
        for p in [
            [0, 0, 0],
            [1, 0, 0],
            [2, 1, 0],
            [2, 2, 0],
            [1, 1, 2],
            [4, 0, 0],
            [3, 1, 0],
        ] {
            let exact =
                2.0 * p.iter().map(|&k| f(k)).product::<f64>() / f(p.iter().sum::<u32>() + 2);
            let q: f64 = TRI6_POINTS
                .iter()
                .zip(TRI6_WEIGHTS)
                .map(|(l, w)| w * (0..3).map(|i| l[i].powi(p[i] as i32)).product::<f64>())
                .sum();
            assert!((q - exact).abs() < 1e-13, "{p:?}: {q} vs {exact}");
        }
    }
}
