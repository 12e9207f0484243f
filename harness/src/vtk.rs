//! ParaView output: particle snapshots as VTK XML unstructured grids (`.vtu`) and a `.pvd`
//! collection that ParaView opens as one time series.
//!
//! Layout, inside the case's output directory (so through the same staging directory as the
//! rest of the report): `vtk/VARIANT.pvd` lists `vtk/VARIANT/step_NNNNNNNN.vtu` with their
//! simulated times. A variant name is made file-safe by replacing every character other than
//! `A-Z a-z 0-9 . _ = -` with `_` (`kgc/exact-ring/R_over_dx=20` becomes
//! `kgc_exact-ring_R_over_dx=20`).
//!
//! Each snapshot is one piece of N points and N `VTK_VERTEX` cells (so every ParaView
//! representation shows the particles). Points are written in particle-id order when the
//! snapshot comes from [`meltsph::Particles`], so point k is the same particle in every file.
//! Point arrays are inline `binary` data: base64 of a UInt64 byte count followed by the
//! little-endian values (`header_type="UInt64"`, no compression). The standard fields of
//! [`Snapshot::of_particles`] are
//!
//! | array | type | meaning |
//! | --- | --- | --- |
//! | `velocity_m_per_s` | Float64 x 3 | u (z = 0) |
//! | `density_kg_per_m3` | Float64 | rho |
//! | `pressure_Pa` | Float64 | p |
//! | `mass_kg_per_m` | Float64 | m (per unit depth) |
//! | `kind` | UInt8 | 0 fluid, 1 wall |
//! | `id` | UInt32 | index at creation |
//! | `temperature_K` | Float64 | T, only when the scene has a temperature field |
//!
//! and a case adds its own named arrays with [`Snapshot::scalar`], [`Snapshot::vector`],
//! [`Snapshot::flag`] and [`Snapshot::integer`] (surface flag, curvature, normals, phase...).
//!
//! Why this writer rather than a crate: vtkio, the Rust VTK crate, has had no stable release
//! since 0.6.3 (2021, built on nom 3 and quick-xml 0.22); its 0.7 has been a release candidate
//! since 2023, and its default features pull in lzma-sys (C). What particles need is small,
//! and this module writes it in about two hundred lines of std Rust plus the `base64` crate.
//! The files are read back in the tests by an independent parser (quick-xml), and were opened
//! once with VTK's own `vtkXMLUnstructuredGridReader` and `vtkPVDReader` (python3-vtk9).

use anyhow::Context;
use base64::Engine;
use base64::engine::general_purpose::STANDARD as BASE64;
use meltsph::{Kind, Particles, Vec2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// When snapshots are written: every `every` steps (step 0 and the last step included).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct VtkOptions {
    /// Steps between snapshots (at least 1).
    pub every: u64,
}

/// The values of one point array.
#[derive(Clone, Debug, PartialEq)]
enum Values {
    /// Float64 with 1 or 3 components per point.
    F64 {
        components: usize,
        data: Vec<f64>,
    },
    U8(Vec<u8>),
    U32(Vec<u32>),
    I32(Vec<i32>),
}

impl Values {
    fn type_name(&self) -> &'static str {
        match self {
            Self::F64 { .. } => "Float64",
            Self::U8(_) => "UInt8",
            Self::U32(_) => "UInt32",
            Self::I32(_) => "Int32",
        }
    }
    fn components(&self) -> usize {
        match self {
            Self::F64 { components, .. } => *components,
            _ => 1,
        }
    }
    /// Little-endian bytes, in the point order `order` (identity when `None`).
    fn bytes(&self, order: Option<&[usize]>) -> Vec<u8> {
        fn collect<T: Copy, const N: usize>(
            v: &[T],
            comps: usize,
            order: Option<&[usize]>,
            le: impl Fn(T) -> [u8; N],
        ) -> Vec<u8> {
            let n = v.len() / comps;
            let mut out = Vec::with_capacity(v.len() * N);
            for k in 0..n {
                let i = order.map_or(k, |o| o[k]);
                for c in 0..comps {
                    out.extend_from_slice(&le(v[i * comps + c]));
                }
            }
            out
        }
        match self {
            Self::F64 { components, data } => collect(data, *components, order, f64::to_le_bytes),
            Self::U8(v) => collect(v, 1, order, u8::to_le_bytes),
            Self::U32(v) => collect(v, 1, order, u32::to_le_bytes),
            Self::I32(v) => collect(v, 1, order, i32::to_le_bytes),
        }
    }
}

/// One snapshot: points and named point arrays (a typed builder).
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    points: Vec<Vec2>,
    /// The point order of the file: `order[k]` is the index of the k-th written point.
    order: Option<Vec<usize>>,
    arrays: Vec<(String, Values)>,
}

impl Snapshot {
    /// A snapshot of these points (m) with no arrays, written in the given order.
    pub fn new(points: &[Vec2]) -> Self {
        Self {
            points: points.to_vec(),
            order: None,
            arrays: Vec::new(),
        }
    }

    /// The standard fields of a particle set (see the module doc), written in id order.
    pub fn of_particles(p: &Particles) -> Self {
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by_key(|&i| p.id[i]);
        let mut s = Self {
            points: p.pos.clone(),
            order: Some(order),
            arrays: Vec::new(),
        };
        s.vector("velocity_m_per_s", &p.vel)
            .scalar("density_kg_per_m3", &p.rho)
            .scalar("pressure_Pa", &p.pressure)
            .scalar("mass_kg_per_m", &p.mass);
        let kind: Vec<u8> = p
            .kind
            .iter()
            .map(|k| match k {
                Kind::Fluid => 0,
                Kind::Wall => 1,
                Kind::Solid => 2,
            })
            .collect();
        s.push("kind", Values::U8(kind));
        s.push("id", Values::U32(p.id.clone()));
        if let Some(t) = &p.temperature {
            s.scalar("temperature_K", t);
        }
        if let Some(t) = &p.max_temperature {
            s.scalar("max_temperature_K", t);
        }
        s
    }

    fn push(&mut self, name: &str, values: Values) -> &mut Self {
        let n = match &values {
            Values::F64 { components, data } => data.len() / components,
            Values::U8(v) => v.len(),
            Values::U32(v) => v.len(),
            Values::I32(v) => v.len(),
        };
        assert_eq!(
            n,
            self.points.len(),
            "point array `{name}` has {n} values for {} points",
            self.points.len()
        );
        assert!(
            !self.arrays.iter().any(|(a, _)| a == name),
            "point array `{name}` added twice"
        );
        self.arrays.push((name.to_string(), values));
        self
    }

    /// Adds a scalar point array (name with its unit, e.g. `curvature_1_per_m`).
    pub fn scalar(&mut self, name: &str, values: &[f64]) -> &mut Self {
        self.push(
            name,
            Values::F64 {
                components: 1,
                data: values.to_vec(),
            },
        )
    }

    /// Adds a 2D vector point array (written with z = 0, e.g. `normal_1`).
    pub fn vector(&mut self, name: &str, values: &[Vec2]) -> &mut Self {
        let data = values.iter().flat_map(|v| [v.x, v.y, 0.0]).collect();
        self.push(
            name,
            Values::F64 {
                components: 3,
                data,
            },
        )
    }

    /// Adds a boolean point array as UInt8 0/1 (e.g. `surface`).
    pub fn flag(&mut self, name: &str, values: &[bool]) -> &mut Self {
        self.push(name, Values::U8(values.iter().map(|&b| b as u8).collect()))
    }

    /// Adds an integer point array (e.g. `phase`).
    pub fn integer(&mut self, name: &str, values: &[i32]) -> &mut Self {
        self.push(name, Values::I32(values.to_vec()))
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The names of the point arrays, in the order they are written.
    pub fn field_names(&self) -> Vec<String> {
        self.arrays.iter().map(|(n, _)| n.clone()).collect()
    }

    /// The file's text.
    pub fn to_vtu(&self) -> String {
        let n = self.points.len();
        let order = self.order.as_deref();
        let mut s = String::with_capacity(64 * n + 1024);
        s.push_str("<?xml version=\"1.0\"?>\n");
        s.push_str(
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
        );
        s.push_str("  <UnstructuredGrid>\n");
        let _ = writeln!(
            s,
            "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
        );
        s.push_str("      <PointData>\n");
        for (name, values) in &self.arrays {
            data_array(
                &mut s,
                Some(name),
                values.type_name(),
                values.components(),
                &values.bytes(order),
            );
        }
        s.push_str("      </PointData>\n");
        s.push_str("      <Points>\n");
        let pts = Values::F64 {
            components: 3,
            data: self.points.iter().flat_map(|p| [p.x, p.y, 0.0]).collect(),
        };
        data_array(&mut s, None, "Float64", 3, &pts.bytes(order));
        s.push_str("      </Points>\n");
        s.push_str("      <Cells>\n");
        let ints = |f: &dyn Fn(u64) -> u64| -> Vec<u8> {
            (0..n as u64).flat_map(|k| f(k).to_le_bytes()).collect()
        };
        data_array(&mut s, Some("connectivity"), "Int64", 1, &ints(&|k| k));
        data_array(&mut s, Some("offsets"), "Int64", 1, &ints(&|k| k + 1));
        // VTK_VERTEX = 1.
        data_array(&mut s, Some("types"), "UInt8", 1, &vec![1u8; n]);
        s.push_str("      </Cells>\n");
        s.push_str("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
        s
    }

    /// Writes the snapshot as a `.vtu` file.
    pub fn write_vtu(&self, path: &Path) -> anyhow::Result<()> {
        std::fs::write(path, self.to_vtu()).with_context(|| format!("writing {}", path.display()))
    }
}

fn data_array(s: &mut String, name: Option<&str>, ty: &str, comps: usize, bytes: &[u8]) {
    let mut payload = Vec::with_capacity(bytes.len() + 8);
    payload.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    payload.extend_from_slice(bytes);
    let name = name.map(|n| format!(" Name=\"{n}\"")).unwrap_or_default();
    let _ = writeln!(
        s,
        "        <DataArray type=\"{ty}\"{name} NumberOfComponents=\"{comps}\" format=\"binary\">{}</DataArray>",
        BASE64.encode(payload)
    );
}

/// A file-safe form of a variant name.
pub fn file_stem(variant: &str) -> String {
    let s: String = variant
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "run".into() } else { s }
}

/// What one series wrote (recorded in the case's `params.json` under `vtk`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeriesRecord {
    /// Variant name.
    pub variant: String,
    /// The `.pvd` file, relative to the case's directory.
    pub pvd: String,
    /// Number of snapshots.
    pub snapshots: usize,
    /// The point arrays of the snapshots.
    pub fields: Vec<String>,
}

/// The time series of one variant: its snapshots and the `.pvd` that lists them.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Series {
    record: SeriesRecord,
    /// (time, file relative to the `.pvd`'s directory).
    entries: Vec<(f64, String)>,
    last_step: Option<u64>,
}

/// Writes the snapshots of every variant of a case under `CASE_DIR/vtk/` (a checkpoint holds
/// it with the series so far).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VtkWriter {
    options: VtkOptions,
    dir: PathBuf,
    series: BTreeMap<String, Series>,
}

impl VtkWriter {
    /// A writer into `case_dir/vtk/` (created on the first snapshot).
    pub fn new(case_dir: &Path, options: VtkOptions) -> Self {
        Self {
            options: VtkOptions {
                every: options.every.max(1),
            },
            dir: case_dir.join("vtk"),
            series: BTreeMap::new(),
        }
    }

    /// The options it writes with.
    pub fn options(&self) -> VtkOptions {
        self.options
    }

    /// Whether a snapshot is due after `step` steps of `variant` (every `every` steps, once
    /// per step).
    pub fn due(&self, variant: &str, step: u64) -> bool {
        step.is_multiple_of(self.options.every)
            && self.series.get(variant).and_then(|s| s.last_step) != Some(step)
    }

    /// Whether `variant` already has a snapshot at `step`.
    pub fn has(&self, variant: &str, step: u64) -> bool {
        self.series.get(variant).and_then(|s| s.last_step) == Some(step)
    }

    /// Writes the snapshot of `variant` after `step` steps at simulated time `time` (s), and
    /// rewrites the variant's `.pvd` so that it lists every snapshot so far.
    pub fn write(
        &mut self,
        variant: &str,
        time: f64,
        step: u64,
        snapshot: &Snapshot,
    ) -> anyhow::Result<()> {
        let stem = file_stem(variant);
        let series = self
            .series
            .entry(variant.to_string())
            .or_insert_with(|| Series {
                record: SeriesRecord {
                    variant: variant.to_string(),
                    pvd: format!("vtk/{stem}.pvd"),
                    snapshots: 0,
                    fields: snapshot.field_names(),
                },
                entries: Vec::new(),
                last_step: None,
            });
        let sub = self.dir.join(&stem);
        std::fs::create_dir_all(&sub).with_context(|| format!("creating {}", sub.display()))?;
        let file = format!("{stem}/step_{step:08}.vtu");
        snapshot.write_vtu(&self.dir.join(&file))?;
        series.entries.push((time, file));
        series.last_step = Some(step);
        series.record.snapshots = series.entries.len();
        for f in snapshot.field_names() {
            if !series.record.fields.contains(&f) {
                series.record.fields.push(f);
            }
        }
        let pvd = self.dir.join(format!("{stem}.pvd"));
        std::fs::write(&pvd, pvd_text(&series.entries))
            .with_context(|| format!("writing {}", pvd.display()))
    }

    /// What was written, one record per variant.
    pub fn records(&self) -> Vec<SeriesRecord> {
        self.series.values().map(|s| s.record.clone()).collect()
    }
}

/// The text of a `.pvd` collection of (time, file) entries.
pub fn pvd_text(entries: &[(f64, String)]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{file}\"/>"
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_stems_are_safe() {
        assert_eq!(
            file_stem("kgc/exact-ring/R_over_dx=20"),
            "kgc_exact-ring_R_over_dx=20"
        );
        assert_eq!(file_stem("a b"), "a_b");
        assert_eq!(file_stem(""), "run");
    }

    #[test]
    fn binary_arrays_carry_a_byte_count_header() {
        let mut s = Snapshot::new(&[Vec2::new(1.0, 2.0), Vec2::new(3.0, 4.0)]);
        s.scalar("p_Pa", &[5.0, 6.0])
            .flag("surface", &[true, false]);
        let text = s.to_vtu();
        let line = text
            .lines()
            .find(|l| l.contains("Name=\"p_Pa\""))
            .expect("array written");
        let b64 = line.split('>').nth(1).unwrap().split('<').next().unwrap();
        let raw = BASE64.decode(b64).unwrap();
        assert_eq!(u64::from_le_bytes(raw[..8].try_into().unwrap()), 16);
        assert_eq!(f64::from_le_bytes(raw[8..16].try_into().unwrap()), 5.0);
        assert!(text.contains("type=\"UInt8\" Name=\"surface\""));
        assert_eq!(s.field_names(), vec!["p_Pa", "surface"]);
    }

    #[test]
    #[should_panic(expected = "has 1 values for 2 points")]
    fn arrays_must_match_the_points() {
        let mut s = Snapshot::new(&[Vec2::zeros(), Vec2::zeros()]);
        s.scalar("x", &[1.0]);
    }

    #[test]
    fn particles_are_written_in_id_order() {
        let mut p = Particles::new();
        for k in 0..3 {
            p.push(
                Kind::Fluid,
                Vec2::new(k as f64, 0.0),
                Vec2::zeros(),
                1000.0,
                1.0,
            );
        }
        p.permute(&[2, 0, 1]);
        let s = Snapshot::of_particles(&p);
        assert_eq!(s.order.as_deref(), Some(&[1usize, 2, 0][..]));
        let bytes = Values::U32(p.id.clone()).bytes(s.order.as_deref());
        let ids: Vec<u32> = bytes
            .chunks(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(ids, vec![0, 1, 2]);
        assert!(!s.field_names().contains(&"temperature_K".to_string()));
    }

    #[test]
    fn writer_snapshots_once_per_due_step() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = VtkWriter::new(dir.path(), VtkOptions { every: 10 });
        let snap = Snapshot::new(&[Vec2::zeros()]);
        assert!(w.due("a", 0) && !w.due("a", 5) && w.due("a", 10));
        w.write("a", 0.0, 0, &snap).unwrap();
        assert!(!w.due("a", 0) && w.has("a", 0) && w.due("b", 0));
        w.write("a", 0.5, 10, &snap).unwrap();
        let pvd = std::fs::read_to_string(dir.path().join("vtk/a.pvd")).unwrap();
        assert_eq!(pvd.matches("<DataSet").count(), 2);
        assert!(pvd.contains("file=\"a/step_00000010.vtu\""));
        assert_eq!(w.records()[0].snapshots, 2);
        assert_eq!(w.records()[0].pvd, "vtk/a.pvd");
    }
}
