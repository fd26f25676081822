//! A material of a job: neo-Hookean, 5-term Mooney–Rivlin or small-strain elastic (E, nu),
//! with its volumetric stiffness by `nu` or `d1_per_kpa` and its density; converted once
//! into the core's [`Material`].

use crate::spec_error::{pointer_key, SpecError};
use mammasim_fe::material::{
    bulk_modulus_from_d1, bulk_modulus_from_nu, drucker_check, Law, Material, MooneyRivlin,
    NeoHookean,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A material; volumetric stiffness by `nu` or `d1_per_kpa` (exactly one, for the
/// hyperelastic models).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialSpec {
    NeoHookean {
        c10_kpa: f64,
        nu: Option<f64>,
        d1_per_kpa: Option<f64>,
        #[serde(default = "default_density")]
        density_kg_m3: f64,
    },
    MooneyRivlin {
        c10_kpa: f64,
        #[serde(default)]
        c01_kpa: f64,
        #[serde(default)]
        c11_kpa: f64,
        #[serde(default)]
        c20_kpa: f64,
        #[serde(default)]
        c02_kpa: f64,
        nu: Option<f64>,
        d1_per_kpa: Option<f64>,
        #[serde(default = "default_density")]
        density_kg_m3: f64,
    },
    Elastic {
        e_kpa: f64,
        nu: f64,
        #[serde(default = "default_density")]
        density_kg_m3: f64,
    },
}

fn default_density() -> f64 {
    1000.0
}

pub fn finite(pointer: &str, v: f64) -> Result<f64, SpecError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SpecError::new(pointer, "must be a finite number"))
    }
}

/// The largest hyperelastic coefficient taken, kPa: 10 GPa, stiffer than cortical bone. A
/// larger one is a unit slip (Pa for kPa, a stray exponent), and would only surface later as
/// an inverted element or a Newton blow-up.
pub const MAX_COEFFICIENT_KPA: f64 = 1e7;

/// A hyperelastic coefficient: finite and within [`MAX_COEFFICIENT_KPA`] in size.
fn coefficient(pointer: &str, v: f64) -> Result<f64, SpecError> {
    let v = finite(pointer, v)?;
    if v.abs() > MAX_COEFFICIENT_KPA {
        return Err(SpecError::new(
            pointer,
            format!("{v} kPa is beyond {MAX_COEFFICIENT_KPA:e} kPa (10 GPa): check the unit (kPa)"),
        ));
    }
    Ok(v)
}

fn poisson(pointer: &str, nu: f64) -> Result<f64, SpecError> {
    if nu.is_finite() && nu > 0.0 && nu < 0.5 {
        Ok(nu)
    } else {
        Err(SpecError::new(
            pointer,
            format!("Poisson's ratio {nu} is outside (0, 0.5)"),
        ))
    }
}

/// The largest density taken, kg/m^3 (osmium is 22 590).
const MAX_DENSITY: f64 = 1e5;

fn density(pointer: &str, rho: f64) -> Result<f64, SpecError> {
    if rho.is_finite() && (0.0..=MAX_DENSITY).contains(&rho) {
        Ok(rho)
    } else {
        Err(SpecError::new(
            pointer,
            format!("density {rho} must be in 0..={MAX_DENSITY} kg/m^3"),
        ))
    }
}

impl MaterialSpec {
    /// The material, with warnings (negative coefficients, Drucker instability).
    pub fn to_material(&self, pointer: &str) -> Result<(Material, Vec<String>), SpecError> {
        let mut warnings = Vec::new();
        let bulk = |mu: f64, nu: Option<f64>, d1: Option<f64>| -> Result<f64, SpecError> {
            match (nu, d1) {
                (Some(nu), None) => Ok(bulk_modulus_from_nu(
                    mu,
                    poisson(&format!("{pointer}/nu"), nu)?,
                )),
                (None, Some(d1)) if d1.is_finite() && d1 > 0.0 => Ok(bulk_modulus_from_d1(d1)),
                (None, Some(d1)) => Err(SpecError::new(
                    format!("{pointer}/d1_per_kpa"),
                    format!("D1 = {d1} must be > 0"),
                )),
                (Some(_), Some(_)) => Err(SpecError::new(
                    pointer,
                    "give either nu or d1_per_kpa, not both",
                )),
                (None, None) => Err(SpecError::new(
                    format!("{pointer}/nu"),
                    "volumetric stiffness missing: give nu or d1_per_kpa",
                )),
            }
        };
        let m = match self {
            MaterialSpec::NeoHookean {
                c10_kpa,
                nu,
                d1_per_kpa,
                density_kg_m3,
            } => {
                let c10 = coefficient(&format!("{pointer}/c10_kpa"), *c10_kpa)?;
                if c10 <= 0.0 {
                    return Err(SpecError::new(
                        format!("{pointer}/c10_kpa"),
                        "C10 must be > 0",
                    ));
                }
                let law = Law::NeoHookean(NeoHookean { c10 });
                Material::new(
                    law,
                    bulk(2.0 * c10, *nu, *d1_per_kpa)?,
                    density(&format!("{pointer}/density_kg_m3"), *density_kg_m3)?,
                )
            }
            MaterialSpec::MooneyRivlin {
                c10_kpa,
                c01_kpa,
                c11_kpa,
                c20_kpa,
                c02_kpa,
                nu,
                d1_per_kpa,
                density_kg_m3,
            } => {
                let names = ["c10_kpa", "c01_kpa", "c11_kpa", "c20_kpa", "c02_kpa"];
                let vals = [*c10_kpa, *c01_kpa, *c11_kpa, *c20_kpa, *c02_kpa];
                for (n, v) in names.iter().zip(vals) {
                    coefficient(&format!("{pointer}/{n}"), v)?;
                }
                let mr = MooneyRivlin {
                    c10: vals[0],
                    c01: vals[1],
                    c11: vals[2],
                    c20: vals[3],
                    c02: vals[4],
                };
                let mu = 2.0 * (mr.c10 + mr.c01);
                if mu <= 0.0 {
                    return Err(SpecError::new(
                        format!("{pointer}/c10_kpa"),
                        format!("initial shear modulus 2 (C10 + C01) = {mu} must be > 0"),
                    ));
                }
                if mr.has_negative_coefficient() {
                    warnings.push(format!(
                        "{pointer}: negative Mooney–Rivlin coefficients; check stability"
                    ));
                }
                for w in drucker_check(&Law::MooneyRivlin(mr)) {
                    warnings.push(format!("{pointer}: {w}"));
                }
                Material::new(
                    Law::MooneyRivlin(mr),
                    bulk(mu, *nu, *d1_per_kpa)?,
                    density(&format!("{pointer}/density_kg_m3"), *density_kg_m3)?,
                )
            }
            MaterialSpec::Elastic {
                e_kpa,
                nu,
                density_kg_m3,
            } => {
                let e = finite(&format!("{pointer}/e_kpa"), *e_kpa)?;
                if e <= 0.0 {
                    return Err(SpecError::new(format!("{pointer}/e_kpa"), "E must be > 0"));
                }
                Material::elastic(
                    e,
                    poisson(&format!("{pointer}/nu"), *nu)?,
                    density(&format!("{pointer}/density_kg_m3"), *density_kg_m3)?,
                )
            }
        };
        Ok((m, warnings))
    }
}

/// Every material of a name → material map, converted once, with their warnings; `at` is the
/// map's pointer.
pub fn convert_materials(
    at: &str,
    specs: &BTreeMap<String, MaterialSpec>,
) -> Result<(BTreeMap<String, Material>, Vec<String>), SpecError> {
    if specs.is_empty() {
        return Err(SpecError::new(at, "at least one material is needed"));
    }
    let mut out = BTreeMap::new();
    let mut warnings = Vec::new();
    for (name, m) in specs {
        let (mat, w) = m.to_material(&format!("{at}/{}", pointer_key(name)))?;
        warnings.extend(w);
        out.insert(name.clone(), mat);
    }
    Ok((out, warnings))
}
