//! The crate's error type.

/// Everything that can be wrong with a geometry or a query against it.
///
/// Every variant names the offending parameter, the value it got and the range it allows, so the
/// driver can print an actionable message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A length (`L`, `D`, `l`, `H`) is not a positive finite number.
    #[error("{param} = {value} must be a positive finite length")]
    NonPositiveLength {
        /// Parameter name (`length`, `depth`, `constriction_length`, `height`).
        param: &'static str,
        /// Value received.
        value: f64,
    },
    /// The constriction gap `h` is outside `(0, H)`.
    #[error(
        "gap h = {value} must lie in (0, {height}): h <= 0 closes the channel, h >= H = {height} is wider than the channel"
    )]
    GapOutOfRange {
        /// Value received.
        value: f64,
        /// Channel height `H`.
        height: f64,
    },
    /// The constriction is longer than the channel period.
    #[error("constriction length l = {value} must lie in (0, L = {length}]")]
    ConstrictionTooLong {
        /// Value received.
        value: f64,
        /// Channel length `L`.
        length: f64,
    },
    /// The exponent `d` of the `sin^d` profile is below 1 (or not finite).
    #[error("exponent d = {value} must be a finite number >= 1")]
    ExponentTooSmall {
        /// Value received.
        value: f64,
    },
    /// The offset `yb` would make a wall bulge outward.
    #[error(
        "offset yb = {value} must lie in [-{half_height}, {half_height}] (0: symmetric, {half_height}: flat bottom wall)"
    )]
    OffsetOutOfRange {
        /// Value received.
        value: f64,
        /// Half the channel height `y_w = H/2`.
        half_height: f64,
    },
    /// An unknown preset name.
    #[error("unknown geometry preset {name:?}; known presets: S4, S6, S8, A6, R6, D6")]
    UnknownPreset {
        /// Name received.
        name: String,
    },
    /// A tabulated profile with too few samples.
    #[error("tabulated profile needs at least {min} samples (both ends included), got {got}")]
    TableTooShort {
        /// Samples received.
        got: usize,
        /// Minimum number of samples.
        min: usize,
    },
    /// A wall's table has a different length than the `x` table.
    #[error("tabulated profile: {wall} has {got} values but x has {expected}")]
    TableLengthMismatch {
        /// `top` or `bottom`.
        wall: &'static str,
        /// Length of `x`.
        expected: usize,
        /// Length of the wall table.
        got: usize,
    },
    /// The `x` samples of a table do not increase strictly (or are not finite).
    #[error("tabulated profile: x must increase strictly, but x[{index}] = {value} follows x[{}] = {previous}", index - 1)]
    TableNotMonotone {
        /// Index of the offending sample (>= 1).
        index: usize,
        /// Its `x`.
        value: f64,
        /// The previous `x`.
        previous: f64,
    },
    /// The table does not span exactly one period.
    #[error(
        "tabulated profile spans {span} in x but the channel length is L = {length}: give both ends x0 and x0 + L"
    )]
    TableSpan {
        /// `x_last - x_first`.
        span: f64,
        /// Channel length.
        length: f64,
    },
    /// The first and last values of a wall table differ (non-periodic profile).
    #[error(
        "tabulated {wall} wall is not periodic: first value {first} and last value {last} differ by more than {tol}"
    )]
    TableNotPeriodic {
        /// `top` or `bottom`.
        wall: &'static str,
        /// First value.
        first: f64,
        /// Last value.
        last: f64,
        /// Allowed difference.
        tol: f64,
    },
    /// A wall value is not finite.
    #[error("tabulated {wall} wall: value {value} at index {index} is not finite")]
    NonFiniteValue {
        /// `top` or `bottom`.
        wall: &'static str,
        /// Sample index.
        index: usize,
        /// Value.
        value: f64,
    },
    /// A rounded step's corner radius is too small for its drop (the wall would be too steep).
    #[error(
        "corner radius r = {value} must be >= {min}: a smaller radius turns the wall by more than {max_turn_deg} degrees"
    )]
    CornerRadiusTooSmall {
        /// Value received.
        value: f64,
        /// Smallest allowed radius for the step's drop.
        min: f64,
        /// Largest turn angle of a corner arc.
        max_turn_deg: f64,
    },
    /// A rounded step's transitions do not fit into the throat or the straight part.
    #[error(
        "corner radius r = {value} makes each transition 2 x {half_width} long, but only 2 x {room} fits (half the step length, half the straight part): lower r or lengthen the step"
    )]
    CornerRadiusTooLarge {
        /// Value received.
        value: f64,
        /// Half the horizontal extent of one transition.
        half_width: f64,
        /// Half of the shorter of the throat and the straight part.
        room: f64,
    },
    /// The walls touch or cross (the gap is not positive).
    #[error("walls touch or cross at x = {x}: top y = {top} <= bottom y = {bottom}")]
    WallsCross {
        /// Where.
        x: f64,
        /// Top wall height.
        top: f64,
        /// Bottom wall height.
        bottom: f64,
    },
    /// A point of a capsule lies outside the channel or closer than the margin to a wall.
    #[error(
        "capsule point {index} at ({}, {}, {}) is not inside the channel with margin {margin}: signed wall distance {distance} (allowed: >= {margin})",
        point[0], point[1], point[2]
    )]
    CapsuleOutside {
        /// Index of the first offending point.
        index: usize,
        /// The point.
        point: [f64; 3],
        /// Its signed distance to the walls (negative outside).
        distance: f64,
        /// Required margin.
        margin: f64,
    },
}
