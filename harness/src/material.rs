//! Material files: `reference-data/materials/<name>.json` (Tables 3 and 4 of the paper as
//! printed), read into [`meltsph::material::Material`].
//!
//! A case with a material takes `--set material=NAME` (a file of `reference-data/materials/`,
//! `ti6al4v` or `316l`) or `--set material=PATH.json` (any file of the same form), so that a
//! user adds an alloy by writing a file. A file with a missing field, an unknown key, a
//! non-ascending temperature or a property out of its physical range (a negative
//! conductivity...) is refused before anything runs (exit 2), with the file, the field and the
//! allowed range in the message.
//!
//! The form: scalars in SI units with the unit in the key; each temperature-dependent property
//! a list of pieces, each `{"from_K": T or null, "a": .., "b": .., "t0_K": .., "printed": ".."}`
//! meaning a + b (T - t0) from `from_K` (null: the lower end of `temperature_range_K`) up to
//! the next piece's start, with the row as the table prints it in `printed`; the surface
//! tension a linear `{"value_N_per_m", "slope_N_per_m_K", "reference_K"}`, whose slope must be
//! minus the printed Marangoni coefficient (the table lists its magnitude).

use meltsph::material::Material;
use meltsph::property::{Piece, Property};
use meltsph::surface::SigmaModel;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// One piece of a property as the file writes it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PieceFile {
    /// Start (K); null for the lower end of the material's temperature range.
    #[serde(rename = "from_K")]
    from: Option<f64>,
    a: f64,
    #[serde(default)]
    b: f64,
    #[serde(rename = "t0_K", default)]
    t0: f64,
    /// The row as printed (documentation).
    #[allow(dead_code)]
    printed: String,
}

/// sigma(T) as the file writes it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SigmaFile {
    #[serde(rename = "value_N_per_m")]
    value_n_per_m: f64,
    #[serde(rename = "slope_N_per_m_K")]
    slope_n_per_m_k: f64,
    #[serde(rename = "reference_K")]
    reference: f64,
    #[allow(dead_code)]
    printed: String,
}

/// The printed Marangoni coefficient.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MarangoniFile {
    #[serde(rename = "magnitude_N_per_m_K")]
    magnitude_n_per_m_k: f64,
    #[allow(dead_code)]
    printed: String,
}

/// A material file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialFile {
    name: String,
    #[allow(dead_code)]
    source: String,
    #[serde(rename = "temperature_range_K")]
    temperature_range: [f64; 2],
    #[serde(rename = "melting_temperature_K")]
    melting_temperature: f64,
    #[serde(rename = "phase_change_band_K")]
    band: f64,
    #[serde(rename = "boiling_temperature_K")]
    boiling_temperature: f64,
    #[serde(rename = "latent_heat_fusion_J_per_kg")]
    latent_heat_fusion_j_per_kg: f64,
    #[serde(rename = "latent_heat_vaporisation_J_per_kg")]
    latent_heat_vaporisation_j_per_kg: f64,
    molar_mass_kg_per_mol: f64,
    emissivity: f64,
    #[serde(rename = "convection_coefficient_W_per_m2_K")]
    convection_coefficient: f64,
    density_kg_per_m3: Vec<PieceFile>,
    #[serde(rename = "conductivity_W_per_m_K")]
    conductivity: Vec<PieceFile>,
    #[serde(rename = "heat_capacity_J_per_kg_K")]
    heat_capacity: Vec<PieceFile>,
    #[serde(rename = "viscosity_Pa_s")]
    viscosity_pa_s: Vec<PieceFile>,
    surface_tension: SigmaFile,
    marangoni_coefficient: MarangoniFile,
    /// Remarks on fields that do not come from the paper (free text, per field).
    #[serde(default)]
    #[allow(dead_code)]
    notes: BTreeMap<String, String>,
}

/// Why a material file is refused: the file, the field and what is allowed.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialFileError {
    /// The file.
    pub path: PathBuf,
    /// The field (key), or empty when the file itself is the problem.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for MaterialFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "material file {}: {}", self.path.display(), self.message)
        } else {
            write!(
                f,
                "material file {}: field `{}`: {}",
                self.path.display(),
                self.field,
                self.message
            )
        }
    }
}

impl std::error::Error for MaterialFileError {}

/// The names of the materials in `reference-data/materials/`.
pub const NAMES: &[&str] = &["ti6al4v", "316l"];

/// The file a `material` value names: a path when it ends in `.json`, else the file of that
/// name in `reference-data/materials/`.
pub fn path_of(value: &str) -> PathBuf {
    if value.ends_with(".json") {
        PathBuf::from(value)
    } else {
        crate::reference::default_root()
            .join("materials")
            .join(format!("{value}.json"))
    }
}

/// Reads and checks the material a `material` value names.
pub fn load(value: &str) -> Result<Material, MaterialFileError> {
    load_file(&path_of(value))
}

/// Reads and checks a material file.
pub fn load_file(path: &Path) -> Result<Material, MaterialFileError> {
    let text = std::fs::read_to_string(path).map_err(|e| MaterialFileError {
        path: path.to_path_buf(),
        field: String::new(),
        message: format!(
            "cannot be read ({e}); a material is a name of reference-data/materials/ ({}) \
             or a path to a .json file",
            NAMES.join(", ")
        ),
    })?;
    parse(path, &text)
}

/// Checks the text of a material file (`path` names it in the errors).
pub fn parse(path: &Path, text: &str) -> Result<Material, MaterialFileError> {
    let err = |field: &str, message: String| MaterialFileError {
        path: path.to_path_buf(),
        field: field.into(),
        message,
    };
    let file: MaterialFile = serde_path_to_error::deserialize(
        &mut serde_json::Deserializer::from_str(text),
    )
    .map_err(|e| {
        let msg = e.inner().to_string();
        // serde names a missing or unknown field in its message (the path is then the
        // object that has or lacks it); any other error is at the path.
        let named = msg
            .split('`')
            .nth(1)
            .filter(|_| msg.contains("field"))
            .map(|k| {
                if k.is_empty() {
                    "\"\"".to_string()
                } else {
                    k.to_string()
                }
            });
        let at = e.path().to_string();
        let field = if at.is_empty() || at == "." {
            named.unwrap_or_default()
        } else {
            at
        };
        err(&field, msg)
    })?;
    let [t_lo, t_hi] = file.temperature_range;
    if !(t_lo > 0.0 && t_hi > t_lo && t_hi.is_finite()) {
        return Err(err(
            "temperature_range_K",
            format!("[{t_lo}, {t_hi}]: it must be [T_lo, T_hi] with 0 < T_lo < T_hi, finite"),
        ));
    }
    let property = |field: &str, pieces: &[PieceFile]| -> Result<Property, MaterialFileError> {
        if pieces.is_empty() {
            return Err(err(field, "needs at least one piece".into()));
        }
        let mut out = Vec::with_capacity(pieces.len());
        for (k, p) in pieces.iter().enumerate() {
            let from = match (k, p.from) {
                (0, None) => t_lo,
                (0, Some(t)) if t <= t_lo => t_lo,
                (0, Some(t)) => {
                    return Err(err(
                        field,
                        format!(
                            "the first piece starts at {t} K, above the range's lower end \
                             {t_lo} K: start it at null (the lower end)"
                        ),
                    ));
                }
                (_, None) => {
                    return Err(err(
                        field,
                        format!("piece {k} has no start (`from_K`): only the first may be null"),
                    ));
                }
                (_, Some(t)) => t,
            };
            if from >= t_hi {
                return Err(err(
                    field,
                    format!(
                        "piece {k} starts at {from} K, not below the range's upper end {t_hi} K"
                    ),
                ));
            }
            out.push(Piece {
                from,
                a: p.a,
                b: p.b,
                t0: p.t0,
            });
        }
        Property::from_pieces(out, t_hi).map_err(|e| err(field, e.0))
    };
    let slope = file.surface_tension.slope_n_per_m_k;
    let magnitude = file.marangoni_coefficient.magnitude_n_per_m_k;
    if !((slope + magnitude).abs() <= 1e-12 * magnitude.abs().max(1e-30)) {
        return Err(err(
            "marangoni_coefficient",
            format!(
                "magnitude {magnitude} N/(m K) must equal minus the surface tension's slope \
                 {slope} N/(m K) (the table prints |d sigma / dT|; sigma falls with T)"
            ),
        ));
    }
    let material = Material {
        name: file.name,
        melting_temperature: file.melting_temperature,
        band: file.band,
        boiling_temperature: file.boiling_temperature,
        latent_heat_fusion: file.latent_heat_fusion_j_per_kg,
        latent_heat_vaporisation: file.latent_heat_vaporisation_j_per_kg,
        molar_mass: file.molar_mass_kg_per_mol,
        emissivity: file.emissivity,
        convection_coefficient: file.convection_coefficient,
        density: property("density_kg_per_m3", &file.density_kg_per_m3)?,
        conductivity: property("conductivity_W_per_m_K", &file.conductivity)?,
        heat_capacity: property("heat_capacity_J_per_kg_K", &file.heat_capacity)?,
        viscosity: property("viscosity_Pa_s", &file.viscosity_pa_s)?,
        surface_tension: SigmaModel {
            sigma: file.surface_tension.value_n_per_m,
            dsigma_dt: slope,
            t_ref: file.surface_tension.reference,
        },
    };
    material.validate().map_err(|e| err(&e.field, e.message))?;
    Ok(material)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_materials_load_with_their_tables() {
        let ti = load("ti6al4v").unwrap();
        assert_eq!((ti.solidus(), ti.liquidus()), (1823.0, 2023.0));
        // Table 3 rows at sample temperatures.
        assert!((ti.conductivity.at(1000.0) - (1.260 + 0.016 * 1000.0)).abs() < 1e-12);
        assert!((ti.conductivity.at(1500.0) - (3.513 + 0.013 * 1500.0)).abs() < 1e-12);
        assert!((ti.conductivity.at(2500.0) - (-12.752 + 0.024 * 2500.0)).abs() < 1e-12);
        assert!((ti.heat_capacity.at(1000.0) - (483.04 + 0.22 * 1000.0)).abs() < 1e-12);
        assert!((ti.heat_capacity.at(1500.0) - (412.70 + 0.18 * 1500.0)).abs() < 1e-12);
        let mushy = 0.5 * ((412.70 + 0.18 * 1823.0) + 831.0) + 2.86e5 / 200.0;
        assert!((ti.heat_capacity.at(1900.0) - mushy).abs() < 1e-9);
        assert_eq!(ti.heat_capacity.at(2500.0), 831.0);
        assert_eq!(ti.density.at(1923.0), 4420.0 - 500.0 * 100.0 / 200.0);
        assert!((ti.viscosity.at(1923.0) - (0.05 - 0.045 * 0.5)).abs() < 1e-15);
        assert_eq!(ti.viscosity.at(3000.0), 0.005);
        assert!((ti.surface_tension.at(Some(2023.0)) - (1.0 - 0.28e-3 * 200.0)).abs() < 1e-12);
        let ss = load("316l").unwrap();
        assert_eq!((ss.solidus(), ss.liquidus()), (1673.0, 1773.0));
        assert_eq!(ss.conductivity.at(1700.0), 20.93);
        assert_eq!(ss.conductivity.at(1800.0), 209.3);
        assert!(
            (ss.heat_capacity.at(1700.0) - (0.5 * (711.2 + 937.4) + 2.47e5 / 100.0)).abs() < 1e-9
        );
        assert_eq!(ss.density.at(2000.0), 7500.0);
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn bad_files_name_the_file_the_field_and_the_range() {
        let dir = tempfile::tempdir().unwrap();
        let good = std::fs::read_to_string(path_of("ti6al4v")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&good).unwrap();
        let variant = |f: &dyn Fn(&mut serde_json::Value)| {
            let mut w = v.clone();
            f(&mut w);
            serde_json::to_string(&w).unwrap()
        };
        let cases: Vec<(String, &str, &str)> = vec![
            (
                variant(&|w| {
                    w.as_object_mut().unwrap().remove("emissivity");
                }),
                "emissivity",
                "missing",
            ),
            (
                variant(&|w| {
                    w["colour"] = serde_json::json!("grey");
                }),
                "colour",
                "unknown",
            ),
            (
                variant(&|w| {
                    w["conductivity_W_per_m_K"][2]["from_K"] = serde_json::json!(1000.0);
                }),
                "conductivity_W_per_m_K",
                "ascending",
            ),
            (
                variant(&|w| {
                    w["conductivity_W_per_m_K"][0]["a"] = serde_json::json!(-20.0);
                }),
                "conductivity_W_per_m_K",
                ">= 0",
            ),
            (
                variant(&|w| {
                    w["emissivity"] = serde_json::json!(1.5);
                }),
                "emissivity",
                "[0, 1]",
            ),
            (
                variant(&|w| {
                    w["marangoni_coefficient"]["magnitude_N_per_m_K"] = serde_json::json!(1e-3);
                }),
                "marangoni_coefficient",
                "minus",
            ),
        ];
        for (k, (text, field, words)) in cases.iter().enumerate() {
            let p = write(dir.path(), &format!("m{k}.json"), text);
            let e = load_file(&p).unwrap_err();
            let msg = e.to_string();
            assert_eq!(e.path, p);
            assert!(
                msg.contains(field) && msg.contains(words),
                "case {k}: {msg}"
            );
        }
        let e = load("no-such-alloy").unwrap_err();
        assert!(e.to_string().contains("ti6al4v, 316l"), "{e}");
        let p = write(dir.path(), "broken.json", "{ not json");
        assert!(load_file(&p).is_err());
    }
}
