//! The stored solves of a deformed-wall solver's warm start, as a value a caller can keep
//! (a checkpoint) and give back to a solver of the same scene, so that a restarted
//! computation repeats the uninterrupted one bit for bit.

use crate::ChannelError;
use realfft::num_complex::Complex64;

/// First bytes of [`WarmStart::to_bytes`].
const MAGIC: &[u8; 8] = b"CSWARM01";

/// The `(right-hand side, solution)` pairs a deformed-wall solver combines into its next
/// initial guess (`ChannelSolverParams::warm_history` of them, oldest first), in the solver's
/// spectral layout. Only meaningful for a solver of the same channel, grid and parameters;
/// [`crate::ChannelSolver::set_warm_start`] checks the vector lengths.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WarmStart {
    pub(crate) pairs: Vec<(Vec<Complex64>, Vec<Complex64>)>,
}

impl WarmStart {
    /// Number of stored solves.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether no solve is stored (the next solve starts from zero).
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Exact binary form: the 8 bytes `CSWARM01`, the pair count and the vector length (u64),
    /// then per pair the right-hand side and the solution as `re, im` f64 pairs; all little
    /// endian.
    pub fn to_bytes(&self) -> Vec<u8> {
        let len = self.pairs.first().map_or(0, |(b, _)| b.len());
        let mut out = Vec::with_capacity(24 + self.pairs.len() * 2 * len * 16);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(self.pairs.len() as u64).to_le_bytes());
        out.extend_from_slice(&(len as u64).to_le_bytes());
        for (b, x) in &self.pairs {
            for c in b.iter().chain(x) {
                out.extend_from_slice(&c.re.to_le_bytes());
                out.extend_from_slice(&c.im.to_le_bytes());
            }
        }
        out
    }

    /// Reads [`WarmStart::to_bytes`]; a wrong header or length is an error naming it.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, ChannelError> {
        let bad = |reason: String| ChannelError::WarmStart { reason };
        if bytes.len() < 24 || &bytes[..8] != MAGIC {
            return Err(bad("missing the CSWARM01 header".into()));
        }
        let word = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().unwrap_or([0; 8]));
        let (count, len) = (word(8) as usize, word(16) as usize);
        let expected = count
            .checked_mul(len)
            .and_then(|n| n.checked_mul(32))
            .and_then(|n| n.checked_add(24));
        if expected != Some(bytes.len()) {
            return Err(bad(format!(
                "{count} pairs of {len} entries need {} bytes, got {}",
                expected.map_or("too many".into(), |n| n.to_string()),
                bytes.len()
            )));
        }
        let mut values = bytes[24..].chunks_exact(16).map(|c| {
            let re = f64::from_le_bytes(c[..8].try_into().unwrap_or([0; 8]));
            let im = f64::from_le_bytes(c[8..].try_into().unwrap_or([0; 8]));
            Complex64::new(re, im)
        });
        let pairs = (0..count)
            .map(|_| {
                let b: Vec<Complex64> = values.by_ref().take(len).collect();
                let x: Vec<Complex64> = values.by_ref().take(len).collect();
                (b, x)
            })
            .collect();
        Ok(WarmStart { pairs })
    }
}
