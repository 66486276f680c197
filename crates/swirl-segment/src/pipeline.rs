//! The pipeline: [`TscSegmenter`], the canonical order the demonstrations
//! are processed in, and [`TscSegmenter::run_ordered`], the sequence of
//! stages over one [`Context`] (the crate docs' table names each stage's
//! module, parameters and diagnostics key).
use swirl_core::{Demonstration, Segmentation, Segmenter, Trajectory};

use crate::columns::{Columns, dropped_warnings};
use crate::error::Result;
use crate::input::{canonical_order, exact_hold};
use crate::params::SegmentParams;
use crate::{cluster, diagnostics, dwell, labels, noise, regions, timing, transitions, windows};

/// Phase I: windows → (kernel PCA) → DP-GMM → transitions → state-then-time
/// clustering → pruning → ordered regions. See the crate docs.
#[derive(Clone, Debug)]
pub struct TscSegmenter {
    pub(crate) params: SegmentParams,
}

/// What the stages of one run share: the demonstrations and their screened
/// columns, the products of the early stages that later ones read, and the
/// warnings and diagnostics gathered on the way.
pub(crate) struct Context<'a> {
    pub(crate) seg: &'a TscSegmenter,
    pub(crate) prm: &'a SegmentParams,
    pub(crate) n_demos: usize,
    /// Columns of the demonstrations (all, not only the kept ones).
    pub(crate) p_all: usize,
    /// The screened columns; `z` loses the dwells in [`dwell::trim`].
    pub(crate) cols: Columns,
    /// The number of kept columns.
    pub(crate) q: usize,
    /// Whether the states lie on a lattice (decided only with
    /// `denoise_ratio`, before the dwells are left out).
    pub(crate) lattice: bool,
    /// The demonstrations without their dwells ([`dwell::trim`]).
    pub(crate) demos: Vec<Trajectory>,
    /// Per demonstration: the offset of its first kept step in the
    /// caller's demonstration, and its kept length.
    pub(crate) off: Vec<usize>,
    pub(crate) lens: Vec<usize>,
    /// Window offsets: the window of `t` covers `t − left ..= t + right`.
    pub(crate) left: usize,
    pub(crate) right: usize,
    /// The smoothed end arrival as the last time, per demonstration.
    pub(crate) end_times: Vec<Option<usize>>,
    /// The noise ratio of the kept columns, when an option needs it.
    pub(crate) rho: Option<f64>,
    /// The kept columns smoothed, when their noise is high ([`noise::denoise`]).
    pub(crate) smoothed: Option<Vec<Vec<f64>>>,
    pub(crate) warnings: Vec<String>,
    pub(crate) diag: serde_json::Map<String, serde_json::Value>,
}

impl Context<'_> {
    /// The series the window features and the merge's laws see: the kept
    /// columns, smoothed when they are noisy.
    pub(crate) fn zf(&self) -> &[Vec<f64>] {
        self.smoothed.as_deref().unwrap_or(&self.cols.z)
    }

    /// Whether the smoothing of high noise is on.
    pub(crate) fn denoised(&self) -> bool {
        self.smoothed.is_some()
    }
}

impl TscSegmenter {
    /// Validate the parameters.
    pub fn new(params: SegmentParams) -> Result<TscSegmenter> {
        params.validate()?;
        Ok(TscSegmenter { params })
    }

    /// The parameters.
    pub fn params(&self) -> &SegmentParams {
        &self.params
    }

    /// The window features the window DP-GMM clusters (before any kernel
    /// PCA): row-major `n_windows × dim`, pooled over the demonstrations in
    /// the given order. For side-by-side measurements.
    pub fn window_features(&self, demos: &[&dyn Demonstration]) -> Result<(Vec<f64>, usize)> {
        self.check_input(demos)?;
        let cols = self.screen_columns(demos);
        let lens: Vec<usize> = demos.iter().map(|d| d.len()).collect();
        Ok(self.features(&cols.z, cols.kept.len(), &lens))
    }

    /// One run of the pipeline ([`TscSegmenter::run`] without the seed
    /// ensemble): the exact holds at both ends stripped, the demonstrations
    /// in canonical order, the stages, and the result back in the caller's
    /// order.
    pub(crate) fn run_once(&self, demos: &[&dyn Demonstration]) -> Result<Segmentation> {
        self.check_input(demos)?;
        // Exact repeats of the first and the last state (holding perfectly
        // still) are left out before anything else, so they change nothing.
        let min_len = self.params.window.max(2);
        let strips: Vec<(usize, usize)> = demos.iter().map(|d| exact_hold(*d, min_len)).collect();
        let owned: Vec<Trajectory> = demos
            .iter()
            .zip(&strips)
            .map(|(d, &(a, b))| Trajectory::from_demo(*d).slice(a..b + 1))
            .collect();
        let stripped: Vec<&dyn Demonstration> = swirl_core::as_dyn(&owned);
        let demos_in = demos;
        let order = canonical_order(&stripped);
        let sorted: Vec<&dyn Demonstration> = order.iter().map(|&i| stripped[i]).collect();
        let offsets: Vec<usize> = order.iter().map(|&i| strips[i].0).collect();
        let mut seg = self.run_ordered(&sorted, &offsets)?;
        // Back to the caller's order.
        let mut transitions = vec![Vec::new(); stripped.len()];
        let mut detected = vec![serde_json::Value::Null; stripped.len()];
        let mut kept = vec![serde_json::Value::Null; stripped.len()];
        let get = |key: &str| {
            seg.diagnostics
                .get(key)
                .and_then(|v| v.as_array())
                .cloned()
                .unwrap_or_default()
        };
        let (det, kst) = (get("transitions_detected"), get("kept_steps"));
        for (k, &i) in order.iter().enumerate() {
            transitions[i] = std::mem::take(&mut seg.transitions[k]);
            if let Some(v) = det.get(k) {
                detected[i] = v.clone();
            }
            if let Some(v) = kst.get(k) {
                kept[i] = v.clone();
            }
        }
        seg.transitions = transitions;
        seg.lengths = demos_in.iter().map(|d| d.len()).collect();
        seg.sources = demos_in.iter().map(|d| d.source().to_string()).collect();
        if let Some(o) = seg.diagnostics.as_object_mut() {
            o.insert(
                "transitions_detected".into(),
                serde_json::Value::Array(detected),
            );
            o.insert("kept_steps".into(), serde_json::Value::Array(kept));
        }
        Ok(seg)
    }

    /// The stages, in order, on demonstrations in canonical order
    /// (`offsets`: each one's first step in the caller's demonstration).
    fn run_ordered(&self, demos: &[&dyn Demonstration], offsets: &[usize]) -> Result<Segmentation> {
        let cols = self.screen_columns(demos);
        let (left, right) = self.offsets();
        let mut cx = Context {
            seg: self,
            prm: &self.params,
            n_demos: demos.len(),
            p_all: demos[0].dim(),
            q: cols.kept.len(),
            warnings: dropped_warnings(&cols),
            cols,
            lattice: false,
            demos: Vec::new(),
            off: Vec::new(),
            lens: Vec::new(),
            left,
            right,
            end_times: Vec::new(),
            rho: None,
            smoothed: None,
            diag: serde_json::Map::new(),
        };
        dwell::trim(&mut cx, demos, offsets);
        noise::denoise(&mut cx);
        let mut labels = windows::cluster(&mut cx)?;
        labels::clean(&mut cx, &mut labels);
        let trans = transitions::detect(&mut cx, &labels);
        let clusters = cluster::cluster(&mut cx, &trans)?;
        let drafts = regions::representatives(&mut cx, &trans, clusters);
        let regions = regions::build(&cx, &trans, &drafts)?;
        let transitions = timing::times(&cx, &trans, &drafts, &regions)?;
        Ok(diagnostics::finish(cx, &drafts, regions, transitions))
    }
}

impl Segmenter for TscSegmenter {
    fn segment(&self, demos: &[&dyn Demonstration]) -> swirl_core::Result<Segmentation> {
        self.run(demos).map_err(Into::into)
    }
}
