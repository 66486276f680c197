//! The enumerated parameters.
use super::*;

/// Kernel applied to the window features before the DP-GMM.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// No embedding: cluster the (standardized) window features directly.
    #[default]
    Linear,
    /// RBF kernel PCA, `κ(x, y) = exp(−γ‖x − y‖²)`; `gamma: None` means `1 / q`
    /// for `q` window features (scikit-learn's default).
    Rbf {
        /// `γ`, or `None` for `1 / q`.
        #[serde(default)]
        gamma: Option<f64>,
    },
}

/// Where the window of time `t` sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum WindowAnchor {
    /// `[x_{t−w+1}, .., x_t]`: the window ends at `t` (the paper's form).
    #[default]
    End,
    /// `[x_{t−⌊(w−1)/2⌋}, .., x_{t+⌈(w−1)/2⌉}]`: centred on `t`.
    Centre,
}

/// How a window of states becomes a feature vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Representation {
    /// `[z_t, Δz, ..]`: the state at `t` and the `w − 1` one-step differences
    /// of the window, each block standardized on its own (an invertible
    /// linear map of the stacked window that exposes the local dynamics).
    #[default]
    Differences,
    /// The stacked states `[z_{t−w+1}, .., z_t]` (the paper's form).
    Stacked,
}

/// When to split a state cluster of transitions in time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum TimeSplit {
    /// Never: one region per state cluster.
    Never,
    /// Only when some demonstration revisits the state cluster (two of its
    /// transitions in the cluster with a transition of another cluster between them).
    #[default]
    Revisit,
    /// Always run the time DP-GMM inside every state cluster (the paper's form).
    Always,
}

/// The noise scale the merge test divides a disagreement by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MergeVariance {
    /// The two clusters' pooled residual variance.
    #[default]
    Pair,
    /// The pooled residual variance of every window cluster before any
    /// merge, fixed while merging.
    Initial,
    /// The smaller of the two clusters' own residual variances.
    Smaller,
}

/// The prior degrees of freedom `ν₀` of the window DP-GMM.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    /// `ν₀ = d + 2` (the weakest prior with a finite expected covariance).
    #[default]
    DPlus2,
    /// `ν₀ = 2d + 1` (the authors' prototypes).
    TwoDPlus1,
    /// An explicit value (must exceed `d − 1`).
    Value(f64),
}

impl Dof {
    /// `ν₀` for dimension `d`.
    pub fn value(self, d: usize) -> f64 {
        match self {
            Dof::DPlus2 => d as f64 + 2.0,
            Dof::TwoDPlus1 => 2.0 * d as f64 + 1.0,
            Dof::Value(v) => v,
        }
    }
}
