//! A marker trace in memory (frame times and named tracks, `None` where a marker is missing)
//! and the tracks a lean or walking analysis takes from it.

use crate::lean_spec::MarkerMap;
use crate::spec_error::SpecError;
use mammasim_study::trace_processing::LeanMarkers;
use std::collections::BTreeMap;

/// A trace in memory: frame times and named marker tracks (`None` = missing).
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerTrace {
    pub times_s: Vec<f64>,
    pub markers: BTreeMap<String, Vec<Option<[f64; 3]>>>,
}

impl MarkerTrace {
    pub fn from_io(t: &mammasim_io::trace::Trace) -> Self {
        let markers = t
            .markers
            .iter()
            .zip(&t.positions_mm)
            .map(|(name, pos)| {
                let track = pos
                    .iter()
                    .map(|p| p.iter().all(|v| v.is_finite()).then_some(*p))
                    .collect();
                (name.clone(), track)
            })
            .collect();
        Self {
            times_s: t.time_s.clone(),
            markers,
        }
    }

    fn track(&self, pointer: &str, name: &str) -> Result<Vec<Option<[f64; 3]>>, SpecError> {
        let t = self.markers.get(name).ok_or_else(|| {
            SpecError::new(
                pointer,
                format!(
                    "the trace has no marker '{name}' (markers: {:?})",
                    self.markers.keys().collect::<Vec<_>>()
                ),
            )
        })?;
        if t.len() != self.times_s.len() {
            return Err(SpecError::new(
                pointer,
                format!(
                    "marker '{name}' has {} frames, the trace {}",
                    t.len(),
                    self.times_s.len()
                ),
            ));
        }
        Ok(t.clone())
    }

    /// The five markers of the lean analysis; `at` is the marker map's pointer.
    pub fn lean_markers(&self, map: &MarkerMap, at: &str) -> Result<LeanMarkers, SpecError> {
        Ok(LeanMarkers {
            lpsis: self.track(&format!("{at}/LPSIS"), &map.lpsis)?,
            rpsis: self.track(&format!("{at}/RPSIS"), &map.rpsis)?,
            t7: self.track(&format!("{at}/T7"), &map.t7)?,
            nipple_left: self.track(&format!("{at}/nipple_left"), &map.nipple_left)?,
            nipple_right: self.track(&format!("{at}/nipple_right"), &map.nipple_right)?,
        })
    }

    /// Clavicle and (if present) right-nipple tracks for walking; gaps are not allowed in
    /// the clavicle (it drives the torso) and are reported by frame.
    pub fn walking(
        &self,
        map: &MarkerMap,
        at: &str,
    ) -> Result<mammasim_study::walking::WalkingTrace, SpecError> {
        let clav = self.track(&format!("{at}/clavicle"), &map.clavicle)?;
        let mut clavicle = Vec::with_capacity(clav.len());
        for (i, p) in clav.iter().enumerate() {
            clavicle.push(p.ok_or_else(|| {
                SpecError::new(
                    format!("{at}/clavicle"),
                    format!(
                        "marker '{}' is missing at frame {i}; it drives the torso",
                        map.clavicle
                    ),
                )
            })?);
        }
        let nipple = match self.markers.get(&map.nipple_right) {
            Some(t) if t.len() == self.times_s.len() && t.iter().all(|p| p.is_some()) => {
                Some((1, t.iter().flatten().copied().collect()))
            }
            _ => None,
        };
        Ok(mammasim_study::walking::WalkingTrace {
            times: self.times_s.clone(),
            clavicle_mm: clavicle,
            nipple,
        })
    }
}
