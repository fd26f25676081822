//! Internal units: length mm, stress kPa (= mN/mm^2), force mN, energy mN mm (= uJ), time s.
//! Inputs keep the papers' units (density kg/m^3, gravity m/s^2).

/// Body force per unit volume in mN/mm^3 from density (kg/m^3) and acceleration (m/s^2):
/// `rho g` N/m^3 = `rho g * 1e-9` N/mm^3 = `rho g * 1e-6` mN/mm^3.
#[inline]
pub fn body_force_mn_per_mm3(density_kg_m3: f64, accel_m_s2: f64) -> f64 {
    density_kg_m3 * accel_m_s2 * 1e-6
}

#[cfg(test)]
mod tests {
    #[test]
    fn hydrostatic_column_gives_rho_g_h() {
        // A 100 mm column of water-like tissue: rho g h = 1000 * 9.81 * 0.1 Pa = 0.981 kPa.
        let f = super::body_force_mn_per_mm3(1000.0, 9.81);
        let p_kpa = f * 100.0; // mN/mm^2 = kPa
        assert!((p_kpa - 0.981).abs() < 1e-12);
    }
}
