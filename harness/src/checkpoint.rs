//! Checkpoints of a running case, and resuming from one.
//!
//! With `--checkpoint-every SECONDS`, a case runs in `OUT/.CASE.partial/` (its staging
//! directory) and writes `checkpoint.bin` there whenever that much wall time has passed since
//! the last write, at the end of a step. The file holds the whole state of the run: the
//! resolved parameters and profile, the ParaView writer's series, and every *leg* so far (a
//! variant's stepping, [`RunContext::begin_leg`]): for each, the simulation's state
//! ([`meltsph::SimulationState`]), what the case has recorded of it (its samples, histories,
//! frames: the leg's record) and where its loop stands. `harness resume OUT/CASE` runs the
//! case again from the file: a leg that had finished is restored at its end without stepping,
//! the leg that was running continues from its state, the rest run as usual; the run is
//! deterministic, so the metrics, time series and snapshots are bitwise those of a run that
//! never stopped. A run that completes (or stops on a monitor) removes the partial directory
//! with its checkpoint; a killed process leaves it for `resume`.
//!
//! The file is written atomically (a temporary sibling, fsync, rename, fsync of the
//! directory): a kill during the write leaves the previous checkpoint whole. Its layout:
//! the magic `MSPHCKPT`, the header's length (u32, little-endian), the header (JSON: format,
//! harness version, the commit it was built from, case, profile, the payload's length and
//! CRC-32), then the payload (postcard). A truncated or corrupt file, another format or
//! another build of the harness is refused with a clear message (exit status 2); it is never
//! resumed.

use anyhow::Context;
use meltsph::{Simulation, SimulationState};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;

use crate::case::{CaseError, Profile};
use crate::vtk::VtkWriter;

/// The checkpoint's file name inside the partial directory.
pub const FILE: &str = "checkpoint.bin";
/// The first bytes of every checkpoint.
pub const MAGIC: &[u8; 8] = b"MSPHCKPT";
/// The layout of the payload; a change of any saved type bumps it.
pub const FORMAT: u32 = 1;

/// Why a checkpoint cannot be resumed (bad input: exit status 2).
#[derive(Debug, Error)]
pub enum CheckpointError {
    /// No checkpoint where one was looked for.
    #[error(
        "no checkpoint to resume for `{case}`: {path} does not exist (a run writes one with \
         --checkpoint-every SECONDS; a run that completed or stopped leaves none)"
    )]
    Missing {
        /// The case directory asked for.
        case: String,
        /// Where the checkpoint would be.
        path: PathBuf,
    },
    /// The file is not a whole checkpoint of this format.
    #[error("checkpoint {path} is unreadable: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// Written by another build of the harness.
    #[error(
        "checkpoint {path} was written by harness {found}, this is harness {expected}: a \
         checkpoint resumes only on the build that wrote it (rerun the case)"
    )]
    OtherVersion {
        /// The file.
        path: PathBuf,
        /// Its writer.
        found: String,
        /// This build.
        expected: String,
    },
}

/// What identifies a checkpoint and checks its payload (the JSON header of the file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// [`FORMAT`].
    pub format: u32,
    /// The harness that wrote it: `VERSION (COMMIT)` ([`build_id`]).
    pub harness: String,
    /// Case id.
    pub case: String,
    /// Profile of the run.
    pub profile: Profile,
    /// Simulated time of the leg that was running (s), for the reader of the header.
    pub time_s: f64,
    /// Bytes of the payload.
    pub payload_bytes: u64,
    /// CRC-32 (IEEE) of the payload.
    pub payload_crc32: u32,
}

/// One leg of a run: a variant's stepping as the checkpoint saw it last.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegRecord {
    /// The variant.
    pub variant: String,
    /// The leg had finished (its state is its end).
    pub done: bool,
    /// Where the leg's loop stands (its next output, for [`crate::scenes::drive_leg`]).
    pub cursor: u64,
    /// Wall time the leg had stepped for.
    pub wall: Duration,
    /// The simulation's step count when the leg began.
    pub first_step: u64,
    /// The simulation's state (postcard of [`SimulationState`]).
    pub state: Vec<u8>,
    /// The case's record of the leg (postcard).
    pub record: Vec<u8>,
}

/// The payload: everything a resumed run needs.
#[derive(Debug, Serialize, Deserialize)]
pub struct Payload {
    /// The resolved parameters (JSON text).
    pub params: String,
    /// The interval between checkpoints (s).
    pub every_s: f64,
    /// The ParaView writer with its series so far (`--vtk`), whose files are in the partial
    /// directory.
    pub vtk: Option<VtkWriter>,
    /// Every leg begun so far, in order (None: a leg that was never saved, e.g. one of a case
    /// whose loop does not checkpoint).
    pub legs: Vec<Option<LegRecord>>,
}

/// The harness build that writes and may read a checkpoint: the version and the commit.
pub fn build_id() -> String {
    let git = crate::run::GitState::of_workspace();
    format!("{} ({})", env!("CARGO_PKG_VERSION"), git.short())
}

/// Writes `payload` to `path` atomically.
pub fn write(path: &Path, header_base: &Header, payload: &Payload) -> anyhow::Result<()> {
    let bytes = postcard::to_stdvec(payload).context("encoding the checkpoint")?;
    let header = Header {
        payload_bytes: bytes.len() as u64,
        payload_crc32: crc32fast::hash(&bytes),
        ..header_base.clone()
    };
    let head = serde_json::to_vec(&header).context("encoding the checkpoint header")?;
    let dir = path.parent().context("a checkpoint path has a directory")?;
    let tmp = dir.join(format!(".{FILE}.tmp"));
    {
        let mut f =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        f.write_all(MAGIC)?;
        f.write_all(&(head.len() as u32).to_le_bytes())?;
        f.write_all(&head)?;
        f.write_all(&bytes)?;
        f.sync_all()
            .with_context(|| format!("syncing {}", tmp.display()))?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .with_context(|| format!("syncing {}", dir.display()))?;
    Ok(())
}

/// Reads and checks the checkpoint at `path`: magic, header, format, build, length and CRC.
pub fn read(path: &Path) -> Result<(Header, Payload), CheckpointError> {
    let corrupt = |reason: String| CheckpointError::Corrupt {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| corrupt(e.to_string()))?;
    let rest = bytes
        .strip_prefix(MAGIC.as_slice())
        .ok_or_else(|| corrupt("it does not start with the checkpoint magic".into()))?;
    if rest.len() < 4 {
        return Err(corrupt("it is truncated inside its header".into()));
    }
    let (len, rest) = rest.split_at(4);
    let len = u32::from_le_bytes(len.try_into().expect("4 bytes")) as usize;
    if rest.len() < len {
        return Err(corrupt("it is truncated inside its header".into()));
    }
    let (head, body) = rest.split_at(len);
    let header: Header =
        serde_json::from_slice(head).map_err(|e| corrupt(format!("its header: {e}")))?;
    if header.format != FORMAT {
        return Err(corrupt(format!(
            "its format is {}, this harness reads format {FORMAT}",
            header.format
        )));
    }
    let expected = build_id();
    if header.harness != expected {
        return Err(CheckpointError::OtherVersion {
            path: path.to_path_buf(),
            found: header.harness,
            expected,
        });
    }
    if body.len() as u64 != header.payload_bytes {
        return Err(corrupt(format!(
            "its payload has {} bytes, its header says {} (truncated?)",
            body.len(),
            header.payload_bytes
        )));
    }
    let crc = crc32fast::hash(body);
    if crc != header.payload_crc32 {
        return Err(corrupt(format!(
            "its payload's CRC-32 is {crc:08x}, its header says {:08x}",
            header.payload_crc32
        )));
    }
    let payload: Payload =
        postcard::from_bytes(body).map_err(|e| corrupt(format!("its payload: {e}")))?;
    Ok((header, payload))
}

/// The checkpointing of one run: where to write, how often, the legs so far, and the legs
/// of the checkpoint being resumed.
#[derive(Debug)]
pub struct Checkpoints {
    file: PathBuf,
    every: Duration,
    header: Header,
    params: String,
    last_write: Instant,
    legs: Vec<Option<LegRecord>>,
    resumed: Vec<Option<LegRecord>>,
    next: usize,
}

impl Checkpoints {
    /// Checkpointing into `dir` every `every` of wall time, for a run of `case` at `profile`
    /// with these resolved parameters; `resumed` are the legs of the checkpoint it continues.
    pub fn new(
        dir: &Path,
        every: Duration,
        case: &str,
        profile: Profile,
        params: &serde_json::Value,
        resumed: Vec<Option<LegRecord>>,
    ) -> Self {
        Self {
            file: dir.join(FILE),
            every,
            header: Header {
                format: FORMAT,
                harness: build_id(),
                case: case.to_string(),
                profile,
                time_s: 0.0,
                payload_bytes: 0,
                payload_crc32: 0,
            },
            params: params.to_string(),
            last_write: Instant::now(),
            legs: Vec::new(),
            resumed,
            next: 0,
        }
    }

    /// How many legs that checkpoint the run has begun (0: the case's loops keep their
    /// samples outside a leg's record and write no checkpoint).
    pub fn legs_begun(&self) -> usize {
        self.next
    }
}

/// A leg of a run (a variant's stepping) with the case's record `R` of it: what the case
/// accumulates as it samples (histories, extrema, frames) must live in `record`, and the
/// loop's position in `cursor` or the record, for a checkpoint to hold the whole run.
#[derive(Debug)]
pub struct Leg<R> {
    index: usize,
    variant: String,
    /// The case's record of the leg.
    pub record: R,
    /// Where the leg's loop stands (the loop's own counter; 0 at the start).
    pub cursor: u64,
    /// The leg had finished when the checkpoint being resumed was written: it is restored at
    /// its end, and its loop must not step.
    pub done: bool,
    /// Wall time the leg stepped for before this process (0 unless resumed).
    pub wall_before: Duration,
    /// The simulation's step count when the leg began (its steps are those since).
    pub first_step: u64,
    /// Whether the leg checkpoints at all (a leg begun without a context that checkpoints,
    /// or with a record that cannot be saved, does not).
    saves: bool,
}

impl<R> Leg<R> {
    /// A leg that is never saved nor restored (a loop whose state is not in a record).
    /// `first_step` is the simulation's step count now.
    pub fn transient(variant: &str, record: R, first_step: u64) -> Self {
        Self {
            index: usize::MAX,
            variant: variant.to_string(),
            record,
            cursor: 0,
            done: false,
            wall_before: Duration::ZERO,
            first_step,
            saves: false,
        }
    }

    /// The variant.
    pub fn variant(&self) -> &str {
        &self.variant
    }
}

fn decode<T: DeserializeOwned>(bytes: &[u8], what: &str) -> Result<T, CaseError> {
    postcard::from_bytes(bytes)
        .map_err(|e| CaseError::Other(anyhow::anyhow!("the checkpoint's {what}: {e}")))
}

fn encode<T: Serialize>(value: &T, what: &str) -> Result<Vec<u8>, CaseError> {
    postcard::to_stdvec(value)
        .map_err(|e| CaseError::Other(anyhow::anyhow!("encoding the checkpoint's {what}: {e}")))
}

impl Checkpoints {
    /// Begins the next leg (see [`crate::case::RunContext::begin_leg`]).
    pub(crate) fn begin<R: Serialize + DeserializeOwned>(
        &mut self,
        variant: &str,
        sim: &mut Simulation,
        record: R,
    ) -> Result<Leg<R>, CaseError> {
        let index = self.next;
        self.next += 1;
        self.legs.push(None);
        let mut leg = Leg {
            index,
            variant: variant.to_string(),
            record,
            cursor: 0,
            done: false,
            wall_before: Duration::ZERO,
            first_step: sim.counters().steps,
            saves: true,
        };
        let Some(saved) = self.resumed.get_mut(index).and_then(Option::take) else {
            return Ok(leg);
        };
        if saved.variant != variant {
            return Err(CaseError::Other(anyhow::anyhow!(
                "the checkpoint's leg {index} is variant `{}`, the case runs `{variant}` there",
                saved.variant
            )));
        }
        let state: SimulationState = decode(&saved.state, "simulation state")?;
        if state.physics() != sim.physics() || state.particles().len() != sim.particles().len() {
            return Err(CaseError::Other(anyhow::anyhow!(
                "the checkpoint's state of variant `{variant}` is not of the scene the case \
                 builds (other physics or particle count)"
            )));
        }
        *sim = Simulation::resume(state).map_err(CaseError::sim(variant))?;
        leg.record = decode(&saved.record, "record")?;
        leg.cursor = saved.cursor;
        leg.done = saved.done;
        leg.wall_before = saved.wall;
        leg.first_step = saved.first_step;
        self.legs[index] = Some(saved);
        Ok(leg)
    }

    /// The record of `leg` at the state of `sim`.
    fn record_of<R: Serialize>(
        leg: &Leg<R>,
        sim: &Simulation,
        wall: Duration,
        done: bool,
    ) -> Result<LegRecord, CaseError> {
        Ok(LegRecord {
            variant: leg.variant.clone(),
            done,
            cursor: leg.cursor,
            wall,
            first_step: leg.first_step,
            state: encode(&sim.state(), "simulation state")?,
            record: encode(&leg.record, "record")?,
        })
    }

    /// Writes a checkpoint with `leg` at the state of `sim` (`wall`: the leg's stepping so
    /// far) when the interval has passed since the last.
    pub(crate) fn save_if_due<R: Serialize>(
        &mut self,
        leg: &Leg<R>,
        sim: &Simulation,
        wall: Duration,
        vtk: Option<&VtkWriter>,
    ) -> Result<(), CaseError> {
        if !leg.saves || self.last_write.elapsed() < self.every {
            return Ok(());
        }
        self.legs[leg.index] = Some(Self::record_of(leg, sim, wall, false)?);
        self.header.time_s = sim.time();
        let payload = Payload {
            params: self.params.clone(),
            every_s: self.every.as_secs_f64(),
            vtk: vtk.cloned(),
            legs: self.legs.clone(),
        };
        write(&self.file, &self.header, &payload).map_err(CaseError::Other)?;
        self.last_write = Instant::now();
        Ok(())
    }

    /// Records `leg` as finished at the state of `sim`, for the checkpoints that follow.
    pub(crate) fn end<R: Serialize>(
        &mut self,
        leg: &Leg<R>,
        sim: &Simulation,
        wall: Duration,
    ) -> Result<(), CaseError> {
        if leg.saves {
            self.legs[leg.index] = Some(Self::record_of(leg, sim, wall, true)?);
        }
        Ok(())
    }
}
