//! The built-in implant catalogue (`data/implant_catalogue.json`): a generic one of round
//! implants, not a manufacturer's. For each profile the projection is a fixed fraction of the
//! base width (low 0.26, moderate 0.32, high 0.38, extra high 0.44) and the width follows from
//! the volume for the dome of [`mammasim_study::implant_shape`] with `k = 1/2`; ids are
//! `round_{profile}_{volume}` for 150 to 750 mL in steps of 25.

use mammasim_study::implant_shape::ImplantShape;
use serde::Deserialize;

#[derive(Deserialize)]
struct Catalogue {
    implants: Vec<ImplantShape>,
}

/// Every entry of the built-in catalogue, read once.
pub fn catalogue() -> &'static [ImplantShape] {
    static ENTRIES: std::sync::OnceLock<Vec<ImplantShape>> = std::sync::OnceLock::new();
    ENTRIES.get_or_init(|| {
        serde_json::from_str::<Catalogue>(include_str!("../data/implant_catalogue.json"))
            .map(|c| c.implants)
            .unwrap_or_default()
    })
}

/// The catalogue entry `id`.
pub fn catalogue_entry(id: &str) -> Option<ImplantShape> {
    catalogue().iter().find(|e| e.id == id).cloned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_catalogue_entry_is_a_dome_of_its_volume() {
        let all = catalogue();
        assert_eq!(all.len(), 100);
        for e in all {
            e.check().unwrap();
            assert!((e.exponent() - 0.5).abs() < 0.02, "{e:?}");
            let rho = e.projection_mm / e.width_mm;
            let expected = match e.profile.as_str() {
                "low" => 0.26,
                "moderate" => 0.32,
                "high" => 0.38,
                "extra_high" => 0.44,
                other => panic!("profile {other}"),
            };
            assert!((rho - expected).abs() < 0.002, "{e:?}");
        }
        let m = catalogue_entry("round_moderate_350").unwrap();
        assert_eq!((m.volume_ml, m.profile.as_str()), (350.0, "moderate"));
        assert!(catalogue_entry("round_moderate_351").is_none());
    }
}
