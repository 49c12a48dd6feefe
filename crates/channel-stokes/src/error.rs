//! Error type of the crate.

/// Errors of `channel-stokes`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ChannelError {
    /// A resolution parameter is out of range.
    #[error("invalid resolution `{name}` = {got}: {expected}")]
    InvalidResolution {
        /// Which parameter (`nx`, `ny`, `nz`).
        name: &'static str,
        /// Given value.
        got: usize,
        /// What is allowed.
        expected: &'static str,
    },
    /// A real parameter is out of range or not finite.
    #[error("invalid parameter `{name}` = {got}: {expected}")]
    InvalidParameter {
        /// Which parameter.
        name: &'static str,
        /// Given value.
        got: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// The walls touch or cross at some grid abscissa.
    #[error("channel closed at x = {x}: gap {gap} <= 0")]
    ClosedChannel {
        /// Abscissa.
        x: f64,
        /// `y_top - y_bot` there.
        gap: f64,
    },
    /// A collocation matrix is numerically singular.
    #[error("singular {what} (pivot {pivot})")]
    SingularSystem {
        /// Which system.
        what: &'static str,
        /// Elimination step that failed.
        pivot: usize,
    },
    /// Two inputs that must have the same length do not.
    #[error("length mismatch for `{name}`: expected {expected}, got {got}")]
    LengthMismatch {
        /// Which input.
        name: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A non-finite number in an input.
    #[error("non-finite value in `{name}` at index {index}")]
    NonFinite {
        /// Which input.
        name: &'static str,
        /// Index of the first offending entry.
        index: usize,
    },
    /// A query point lies outside the channel walls.
    #[error("point {index} at {point:?} lies outside the channel")]
    OutsideChannel {
        /// Index of the point.
        index: usize,
        /// Its coordinates.
        point: [f64; 3],
    },
    /// The finite-difference preconditioner of a deformed channel could not be factored.
    #[error("preconditioner block {block}: {reason}")]
    Preconditioner {
        /// Spanwise mode index `q` of the block.
        block: usize,
        /// What the sparse assembly or factorization reported.
        reason: String,
    },
    /// Warm start data ([`crate::WarmStart`]) that cannot be read.
    #[error("warm start data: {reason}")]
    WarmStart {
        /// What is wrong with it.
        reason: String,
    },
    /// A configuration this solver does not handle (yet).
    #[error("unsupported: {what}")]
    Unsupported {
        /// What.
        what: &'static str,
    },
    /// The Krylov solver did not reach the tolerance.
    #[error(
        "GMRES did not converge: relative residual {residual} after {iterations} iterations (tol {tol})"
    )]
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// True relative residual reached.
        residual: f64,
        /// Requested tolerance.
        tol: f64,
    },
}

impl From<ChannelError> for ggem_stokes::GgemError {
    fn from(e: ChannelError) -> Self {
        ggem_stokes::GgemError::Global {
            source: Box::new(e),
        }
    }
}
