//! Checkpoints: a packing's dynamic state and its stop criterion's memory, tied to the job
//! that wrote them.
//!
//! Layout (little-endian): the magic `PPCK0004`, the job hash and the compaction hash of the
//! writer ([`JobId`]), the payload length and the FNV-1a 64 checksum of the payload, then the
//! payload: steps, particle count, wall height and speed, calm checks, previous Φ, phase, the
//! step the phase began at, the FIRE state (time-step scale, α, positive iterations,
//! iterations), positions and velocities (raw fixed-point bits), and the previous contact
//! numbers. `PPCK0003` (no phase start, no FIRE state; phases 0 and 1 only) is still read. Every
//! length is checked against the file size before anything is allocated, so a forged file
//! is an error, never a panic or an abort.

use crate::protocol::{Phase, Watch};
use crate::setup::packing::Packing;
use polypack_core::{Length, Speed};
use std::fmt;

/// The format written now.
const MAGIC: &[u8; 8] = b"PPCK0004";
/// The previous format, still read: without the phase start and the FIRE state.
const MAGIC_3: &[u8; 8] = b"PPCK0003";
/// The prefix every polypack checkpoint starts with; the last four bytes are the version.
const MAGIC_PREFIX: &[u8; 4] = b"PPCK";
/// Bytes before the payload: magic, two hashes, length, checksum.
const HEADER: usize = 8 + 4 * 8;
/// Fixed payload words before the per-particle arrays.
const WORDS: usize = 12;
/// The same in the previous format.
const WORDS_3: usize = 7;

/// Why a checkpoint was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CheckpointError {
    /// The file does not start with a polypack checkpoint's magic.
    NotACheckpoint,
    /// Written by an older polypack, whose checkpoints do not say which job they belong to.
    OldFormat(String),
    /// The file is shorter or longer than its header says.
    Length {
        /// Bytes the header announces (header included).
        expected: u64,
        /// Bytes in the file.
        found: u64,
    },
    /// The payload's checksum does not match: the file was changed or damaged.
    Checksum,
    /// A field of the payload has a value no polypack writes.
    Field(String),
    /// The checkpoint belongs to another job.
    OtherJob {
        /// Its job hash.
        found: u64,
        /// The job hash of the configuration.
        expected: u64,
    },
}

impl fmt::Display for CheckpointError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CheckpointError::NotACheckpoint => f.write_str("not a polypack checkpoint (bad magic)"),
            CheckpointError::OldFormat(v) => write!(
                f,
                "written by an older polypack (format {v}), which does not record its job"
            ),
            CheckpointError::Length { expected, found } => write!(
                f,
                "truncated or padded: the header announces {expected} bytes, the file has {found}"
            ),
            CheckpointError::Checksum => {
                f.write_str("damaged: its checksum does not match (the file changed after it was written)")
            }
            CheckpointError::Field(what) => write!(f, "malformed: {what}"),
            CheckpointError::OtherJob { found, expected } => write!(
                f,
                "it belongs to another job (job hash {found:016x}, this configuration's is {expected:016x})"
            ),
        }
    }
}

impl std::error::Error for CheckpointError {}

/// Which job a checkpoint or record belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JobId {
    /// Hash of every input that can change the trajectory.
    pub job: u64,
    /// The same without the settle phase's settings: jobs that compact alike share it.
    pub compaction: u64,
}

/// A decoded checkpoint, checked for integrity but not yet for its job.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// The job that wrote it.
    pub id: JobId,
    /// Steps done.
    pub steps: u64,
    /// Top wall height, raw bits.
    pub wall_z: i64,
    /// Top wall speed, raw bits.
    pub wall_vz: i64,
    /// Positions, raw bits.
    pub positions: Vec<[i64; 3]>,
    /// Velocities, raw bits.
    pub velocities: Vec<[i64; 3]>,
    /// The stop criterion's memory.
    pub watch: Watch,
}

/// FNV-1a 64 of `bytes`.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Serialises the dynamic state of `p` and the watch `w` for the job `id`.
pub fn encode(p: &Packing, w: &Watch, id: JobId) -> Vec<u8> {
    let n = p.sim.len();
    let mut payload = Vec::with_capacity(8 * WORDS + 48 * n + 8 + 2 * w.prev_counts.len());
    for x in [
        p.sim.steps,
        n as u64,
        p.sim.wall.z.to_bits() as u64,
        p.sim.wall.vz.to_bits() as u64,
        u64::from(w.calm),
        w.prev_phi.to_bits(),
        w.phase.code(),
        w.since,
        w.fire.scale,
        u64::from(w.fire.alpha),
        u64::from(w.fire.positive),
        w.fire.iterations,
    ] {
        payload.extend_from_slice(&x.to_le_bytes());
    }
    for x in &p.sim.positions {
        for c in x {
            payload.extend_from_slice(&c.to_bits().to_le_bytes());
        }
    }
    for v in &p.sim.velocities {
        for c in v {
            payload.extend_from_slice(&c.to_bits().to_le_bytes());
        }
    }
    payload.extend_from_slice(&(w.prev_counts.len() as u64).to_le_bytes());
    for c in &w.prev_counts {
        payload.extend_from_slice(&c.to_le_bytes());
    }
    let mut b = Vec::with_capacity(HEADER + payload.len());
    b.extend_from_slice(MAGIC);
    for x in [id.job, id.compaction, payload.len() as u64, fnv1a(&payload)] {
        b.extend_from_slice(&x.to_le_bytes());
    }
    b.extend_from_slice(&payload);
    b
}

/// Reads little-endian words from a byte slice whose length was checked beforehand.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take<const K: usize>(&mut self) -> Result<[u8; K], CheckpointError> {
        let s = self
            .bytes
            .get(self.at..self.at + K)
            .ok_or_else(|| CheckpointError::Field("a field runs past the end".into()))?;
        self.at += K;
        let mut out = [0u8; K];
        out.copy_from_slice(s);
        Ok(out)
    }

    fn u64(&mut self) -> Result<u64, CheckpointError> {
        self.take::<8>().map(u64::from_le_bytes)
    }

    fn i64(&mut self) -> Result<i64, CheckpointError> {
        self.take::<8>().map(i64::from_le_bytes)
    }

    fn vectors(&mut self, n: usize) -> Result<Vec<[i64; 3]>, CheckpointError> {
        (0..n)
            .map(|_| Ok([self.i64()?, self.i64()?, self.i64()?]))
            .collect()
    }
}

/// Decodes a checkpoint of a packing of `particles` particles: magic, length, checksum and
/// every field are checked; which job it belongs to is left to the caller ([`Checkpoint::id`]).
pub fn decode(bytes: &[u8], particles: usize) -> Result<Checkpoint, CheckpointError> {
    let magic = bytes.get(..8).ok_or(CheckpointError::NotACheckpoint)?;
    if &magic[..4] != MAGIC_PREFIX {
        return Err(CheckpointError::NotACheckpoint);
    }
    let current = magic == MAGIC;
    if !current && magic != MAGIC_3 {
        return Err(CheckpointError::OldFormat(
            String::from_utf8_lossy(&magic[4..]).into_owned(),
        ));
    }
    if bytes.len() < HEADER {
        return Err(CheckpointError::Length {
            expected: HEADER as u64,
            found: bytes.len() as u64,
        });
    }
    let mut header = Reader { bytes, at: 8 };
    let (job, compaction) = (header.u64()?, header.u64()?);
    let (len, checksum) = (header.u64()?, header.u64()?);
    let found = bytes.len() as u64;
    if len.checked_add(HEADER as u64) != Some(found) {
        return Err(CheckpointError::Length {
            expected: len.saturating_add(HEADER as u64),
            found,
        });
    }
    let payload = &bytes[HEADER..];
    if fnv1a(payload) != checksum {
        return Err(CheckpointError::Checksum);
    }
    let mut r = Reader {
        bytes: payload,
        at: 0,
    };
    let steps = r.u64()?;
    let n = r.u64()?;
    if n != particles as u64 {
        return Err(CheckpointError::Field(format!(
            "it holds {n} particles, the configuration {particles}"
        )));
    }
    // Both vector arrays and the counts' length word must fit in what is left.
    let words = if current { WORDS } else { WORDS_3 };
    let need = (n as u128) * 48 + 8 * (words as u128 - 2) + 8;
    if need > (payload.len() - r.at) as u128 {
        return Err(CheckpointError::Field(format!(
            "{n} particles do not fit in {} bytes",
            payload.len()
        )));
    }
    let wall_z = r.i64()?;
    let wall_vz = r.i64()?;
    let calm = u32::try_from(r.u64()?)
        .map_err(|_| CheckpointError::Field("the calm-check count exceeds 2^32".into()))?;
    let prev_phi = f64::from_bits(r.u64()?);
    if !prev_phi.is_finite() {
        return Err(CheckpointError::Field(format!(
            "the previous packing fraction is {prev_phi}"
        )));
    }
    let code = r.u64()?;
    let phase = Phase::from_code(code)
        .filter(|p| current || matches!(p, Phase::Compaction | Phase::Settle))
        .ok_or_else(|| {
            CheckpointError::Field(format!("phase {code} is not one polypack writes"))
        })?;
    let (since, fire) = if current {
        let since = r.u64()?;
        let scale = r.u64()?;
        let field = |what: &str, v: u64| {
            u32::try_from(v)
                .map_err(|_| CheckpointError::Field(format!("the FIRE {what} exceeds 2^32")))
        };
        let alpha = field("alpha", r.u64()?)?;
        let positive = field("positive-power count", r.u64()?)?;
        let iterations = r.u64()?;
        if since > steps {
            return Err(CheckpointError::Field(format!(
                "the phase began at step {since}, after the checkpoint's step {steps}"
            )));
        }
        let fire = polypack_core::Fire {
            scale,
            alpha,
            positive,
            iterations,
        };
        (since, fire)
    } else {
        (0, polypack_core::Fire::default())
    };
    let positions = r.vectors(particles)?;
    let velocities = r.vectors(particles)?;
    let k = r.u64()?;
    if k != 0 && k != n {
        return Err(CheckpointError::Field(format!(
            "{k} previous contact numbers for {n} particles"
        )));
    }
    if (payload.len() - r.at) as u128 != 2 * k as u128 {
        return Err(CheckpointError::Field(format!(
            "{} bytes follow {k} previous contact numbers",
            payload.len() - r.at
        )));
    }
    let prev_counts = (0..k)
        .map(|_| r.take::<2>().map(u16::from_le_bytes))
        .collect::<Result<Vec<u16>, _>>()?;
    Ok(Checkpoint {
        id: JobId { job, compaction },
        steps,
        wall_z,
        wall_vz,
        positions,
        velocities,
        watch: Watch {
            calm,
            prev_phi,
            prev_counts,
            phase,
            since,
            fire,
        },
    })
}

impl Checkpoint {
    /// Whether this checkpoint may continue the job `id`: written by that very job, or by
    /// one with the same compaction that had not begun to settle yet.
    pub fn continues(&self, id: JobId) -> bool {
        self.id.job == id.job
            || (self.id.compaction == id.compaction && self.watch.phase == Phase::Compaction)
    }

    /// Puts the state into `p` (freshly set up for the same job) and returns the watch.
    pub fn apply(self, p: &mut Packing) -> Watch {
        let bits = |v: &[i64; 3]| v.map(Length::from_bits);
        p.sim.positions = self.positions.iter().map(bits).collect();
        p.sim.velocities = self
            .velocities
            .iter()
            .map(|v| v.map(Speed::from_bits))
            .collect();
        p.sim.wall.z = Length::from_bits(self.wall_z);
        p.sim.wall.vz = Speed::from_bits(self.wall_vz);
        p.sim.steps = self.steps;
        p.sim.invalidate();
        self.watch
    }
}

/// Decodes `bytes`, checks it continues `id`, and restores it into `p`.
pub fn restore(p: &mut Packing, bytes: &[u8], id: JobId) -> Result<Watch, CheckpointError> {
    let c = decode(bytes, p.sim.len())?;
    if !c.continues(id) {
        return Err(CheckpointError::OtherJob {
            found: c.id.job,
            expected: id.job,
        });
    }
    Ok(c.apply(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packing() -> Packing {
        crate::setup::packing::setup(
            &crate::setup::physics::Physics::default(),
            &crate::setup::sizes::Sizes::Paper,
            1.0,
            40,
            1,
            &crate::setup::packing::Numerics::default(),
        )
        .expect("setup")
    }

    const ID: JobId = JobId {
        job: 11,
        compaction: 22,
    };

    fn watch(phase: Phase) -> Watch {
        Watch {
            calm: 3,
            prev_phi: 0.5,
            prev_counts: vec![4; 40],
            phase,
            since: 0,
            fire: polypack_core::Fire {
                scale: 3 << 31,
                alpha: 12345,
                positive: 7,
                iterations: 99,
            },
        }
    }

    /// Write, read back: the same state and watch; the job and its compaction are checked.
    #[test]
    fn a_checkpoint_round_trips_and_names_its_job() {
        let mut p = packing();
        p.sim.steps = 1234;
        let w = Watch {
            since: 1000,
            ..watch(Phase::Settle)
        };
        let bytes = encode(&p, &w, ID);
        let mut q = packing();
        assert_eq!(restore(&mut q, &bytes, ID), Ok(w.clone()));
        assert_eq!(q.sim.positions, p.sim.positions);
        assert_eq!(q.sim.steps, 1234);
        // Another job is refused; the same compaction only while compacting.
        let other = JobId {
            job: 12,
            compaction: 22,
        };
        assert!(matches!(
            restore(&mut packing(), &bytes, other),
            Err(CheckpointError::OtherJob { found: 11, .. })
        ));
        let compacting = encode(&p, &watch(Phase::Compaction), ID);
        assert!(restore(&mut packing(), &compacting, other).is_ok());
        // Every phase and the FIRE state come back.
        for phase in [Phase::Relax, Phase::Verify, Phase::Relaxed] {
            let w = Watch {
                since: 1234,
                ..watch(phase)
            };
            assert_eq!(restore(&mut packing(), &encode(&p, &w, ID), ID), Ok(w));
        }
    }

    /// A checkpoint of the previous format (no phase start, no FIRE state) is still read,
    /// as a compaction or settle phase; a FIRE phase in it is refused.
    #[test]
    fn the_previous_format_is_read() {
        let p = packing();
        let w = watch(Phase::Settle);
        let mut payload = Vec::new();
        for x in [
            0u64,
            40,
            p.sim.wall.z.to_bits() as u64,
            0,
            3,
            0.5f64.to_bits(),
            1,
        ] {
            payload.extend_from_slice(&x.to_le_bytes());
        }
        for x in p.sim.positions.iter().chain(&p.sim.positions) {
            for c in x {
                let bits = if payload.len() < 8 * WORDS_3 + 24 * 40 {
                    c.to_bits()
                } else {
                    0
                };
                payload.extend_from_slice(&bits.to_le_bytes());
            }
        }
        payload.extend_from_slice(&40u64.to_le_bytes());
        payload.extend(std::iter::repeat_n([4u8, 0], 40).flatten());
        let old = |payload: &[u8]| {
            let mut b = MAGIC_3.to_vec();
            for x in [ID.job, ID.compaction, payload.len() as u64, fnv1a(payload)] {
                b.extend_from_slice(&x.to_le_bytes());
            }
            b.extend_from_slice(payload);
            b
        };
        let c = decode(&old(&payload), 40).expect("previous format");
        assert_eq!(c.watch.phase, Phase::Settle);
        assert_eq!(
            (c.watch.calm, c.watch.prev_counts.clone()),
            (w.calm, w.prev_counts)
        );
        assert_eq!(c.watch.fire, polypack_core::Fire::default());
        assert_eq!(
            c.positions,
            p.sim
                .positions
                .iter()
                .map(|x| x.map(|c| c.to_bits()))
                .collect::<Vec<_>>()
        );
        payload[48..56].copy_from_slice(&2u64.to_le_bytes());
        assert!(matches!(
            decode(&old(&payload), 40),
            Err(CheckpointError::Field(_))
        ));
    }

    /// Every single flipped byte, every truncation and a forged length are refused with an
    /// error, never a panic, and nothing is allocated from a forged count.
    #[test]
    fn damaged_and_forged_checkpoints_are_refused() {
        let p = packing();
        let bytes = encode(&p, &watch(Phase::Compaction), ID);
        for k in 0..bytes.len() {
            let mut bad = bytes.clone();
            bad[k] ^= 0x10;
            let r = decode(&bad, 40);
            // A flipped hash byte leaves an intact checkpoint of another job.
            if (8..24).contains(&k) {
                assert!(r.is_ok_and(|c| c.id != ID), "byte {k}");
            } else {
                assert!(r.is_err(), "byte {k} flipped was accepted");
            }
        }
        for cut in 0..bytes.len() {
            assert!(decode(&bytes[..cut], 40).is_err(), "cut at {cut}");
        }
        // A forged particle count with a matching checksum: refused before allocating.
        let mut forged = bytes.clone();
        let n_at = HEADER + 8;
        forged[n_at..n_at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        let sum = fnv1a(&forged[HEADER..]);
        forged[32..40].copy_from_slice(&sum.to_le_bytes());
        assert!(matches!(
            decode(&forged, usize::MAX),
            Err(CheckpointError::Field(_))
        ));
        let e = decode(b"PPCK0002rest", 40).expect_err("old");
        assert_eq!(e, CheckpointError::OldFormat("0002".into()));
        assert_eq!(
            decode(b"hello world", 40),
            Err(CheckpointError::NotACheckpoint)
        );
    }
}
