//! Demonstrations: finite sequences of feature vectors, with optional actions.
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A demonstration: the feature vectors `x_0 .. x_{T-1}` of one recorded
/// execution of the task, and the discrete action taken at each step when
/// it is known.
///
/// Phase I reads only the states; the supervised baseline and MaxEnt-IRL
/// read actions where they are present.
pub trait Demonstration {
    /// Number of time steps `T`.
    fn len(&self) -> usize;
    /// Feature dimension `p`.
    fn dim(&self) -> usize;
    /// The feature vector at step `t` (`t < len()`).
    fn state(&self, t: usize) -> &[f64];
    /// The action taken at step `t`, when recorded.
    fn action(&self, _t: usize) -> Option<usize> {
        None
    }
    /// Where the demonstration came from (a file name), for messages.
    fn source(&self) -> &str {
        ""
    }
    /// Column names, when known.
    fn columns(&self) -> Option<&[String]> {
        None
    }
    /// `len() == 0`.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl<T: Demonstration + ?Sized> Demonstration for &T {
    fn len(&self) -> usize {
        (**self).len()
    }
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn state(&self, t: usize) -> &[f64] {
        (**self).state(t)
    }
    fn action(&self, t: usize) -> Option<usize> {
        (**self).action(t)
    }
    fn source(&self) -> &str {
        (**self).source()
    }
    fn columns(&self) -> Option<&[String]> {
        (**self).columns()
    }
}

/// The default [`Demonstration`]: row-major `Vec<f64>` storage with column
/// names and optional actions.
///
/// Serialized (JSON, RON) as `{columns: [..], states: [[..], ..], actions: [..]?}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TrajectoryRecord", into = "TrajectoryRecord")]
pub struct Trajectory {
    columns: Vec<String>,
    data: Vec<f64>,
    actions: Option<Vec<usize>>,
    source: String,
}

/// Serialized shape of a [`Trajectory`].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRecord {
    /// Column (feature) names.
    pub columns: Vec<String>,
    /// One row per time step.
    pub states: Vec<Vec<f64>>,
    /// Optional action per time step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actions: Option<Vec<usize>>,
}

impl TryFrom<TrajectoryRecord> for Trajectory {
    type Error = Error;
    fn try_from(r: TrajectoryRecord) -> Result<Self> {
        let d = r.columns.len();
        let mut data = Vec::with_capacity(r.states.len() * d);
        for (t, row) in r.states.iter().enumerate() {
            if row.len() != d {
                return Err(Error::Invalid(format!(
                    "state {t} has {} values, expected {d} (one per column)",
                    row.len()
                )));
            }
            data.extend_from_slice(row);
        }
        Trajectory::new(r.columns, data, r.actions)
    }
}

impl From<Trajectory> for TrajectoryRecord {
    fn from(t: Trajectory) -> Self {
        let d = t.dim();
        TrajectoryRecord {
            states: t.data.chunks_exact(d.max(1)).map(|r| r.to_vec()).collect(),
            columns: t.columns,
            actions: t.actions,
        }
    }
}

impl Trajectory {
    /// Build from column names, row-major data and optional actions.
    /// Checks shapes and that every value is finite.
    pub fn new(columns: Vec<String>, data: Vec<f64>, actions: Option<Vec<usize>>) -> Result<Self> {
        let d = columns.len();
        if d == 0 {
            return Err(Error::Invalid(
                "a demonstration needs at least one column".into(),
            ));
        }
        if !data.len().is_multiple_of(d) {
            return Err(Error::Invalid(format!(
                "{} values do not fill rows of {d} columns",
                data.len()
            )));
        }
        let n = data.len() / d;
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(Error::Invalid(format!(
                "state {} column `{}` is not finite ({})",
                i / d,
                columns[i % d],
                data[i]
            )));
        }
        if let Some(a) = &actions
            && a.len() != n
        {
            return Err(Error::Invalid(format!(
                "{} actions for {n} states",
                a.len()
            )));
        }
        Ok(Trajectory {
            columns,
            data,
            actions,
            source: String::new(),
        })
    }

    /// Build with default column names `x0, x1, ..`.
    pub fn from_rows(dim: usize, data: Vec<f64>, actions: Option<Vec<usize>>) -> Result<Self> {
        Self::new((0..dim).map(|i| format!("x{i}")).collect(), data, actions)
    }

    /// Copy any demonstration into a `Trajectory`.
    pub fn from_demo(d: &dyn Demonstration) -> Self {
        let dim = d.dim();
        let mut data = Vec::with_capacity(d.len() * dim);
        for t in 0..d.len() {
            data.extend_from_slice(d.state(t));
        }
        let actions = (0..d.len())
            .map(|t| d.action(t))
            .collect::<Option<Vec<_>>>();
        let columns = d
            .columns()
            .map(|c| c.to_vec())
            .unwrap_or_else(|| (0..dim).map(|i| format!("x{i}")).collect());
        Trajectory {
            columns,
            data,
            actions: if d.is_empty() { None } else { actions },
            source: d.source().to_string(),
        }
    }

    /// Set the source name used in messages.
    pub fn with_source(mut self, source: impl Into<String>) -> Self {
        self.source = source.into();
        self
    }

    /// Column names.
    pub fn column_names(&self) -> &[String] {
        &self.columns
    }

    /// Row-major data, `len() × dim()`.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// Actions, when recorded.
    pub fn actions(&self) -> Option<&[usize]> {
        self.actions.as_deref()
    }

    /// A copy keeping only the steps in `range`.
    pub fn slice(&self, range: std::ops::Range<usize>) -> Trajectory {
        let d = self.dim();
        Trajectory {
            columns: self.columns.clone(),
            data: self.data[range.start * d..range.end * d].to_vec(),
            actions: self.actions.as_ref().map(|a| a[range.clone()].to_vec()),
            source: self.source.clone(),
        }
    }

    /// A copy keeping only the columns `idx`, in that order (e.g. the
    /// observed columns of a partially observed domain). Fails when an index
    /// is out of range.
    pub fn select_columns(&self, idx: &[usize]) -> Result<Trajectory> {
        let d = self.dim();
        if let Some(&bad) = idx.iter().find(|&&i| i >= d) {
            return Err(Error::Invalid(format!(
                "column {bad} is out of range for a demonstration with {d} columns"
            )));
        }
        let mut data = Vec::with_capacity(self.len() * idx.len());
        for row in self.data.chunks_exact(d.max(1)) {
            data.extend(idx.iter().map(|&i| row[i]));
        }
        let cols = idx.iter().map(|&i| self.columns[i].clone()).collect();
        Ok(Trajectory::new(cols, data, self.actions.clone())?.with_source(self.source.clone()))
    }
}

impl Demonstration for Trajectory {
    fn len(&self) -> usize {
        self.data.len() / self.columns.len()
    }
    fn dim(&self) -> usize {
        self.columns.len()
    }
    fn state(&self, t: usize) -> &[f64] {
        let d = self.columns.len();
        &self.data[t * d..(t + 1) * d]
    }
    fn action(&self, t: usize) -> Option<usize> {
        self.actions.as_ref().map(|a| a[t])
    }
    fn source(&self) -> &str {
        &self.source
    }
    fn columns(&self) -> Option<&[String]> {
        Some(&self.columns)
    }
}

/// View a slice of trajectories as trait objects, the form the phase traits take.
pub fn as_dyn<D: Demonstration>(demos: &[D]) -> Vec<&dyn Demonstration> {
    demos.iter().map(|d| d as &dyn Demonstration).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn select_columns_keeps_the_chosen_columns_in_order() {
        let t = Trajectory::new(
            vec!["a".into(), "b".into(), "c".into()],
            vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            Some(vec![0, 1]),
        )
        .unwrap()
        .with_source("f.csv");
        let s = t.select_columns(&[2, 0]).unwrap();
        assert_eq!(s.column_names(), ["c", "a"]);
        assert_eq!(s.data(), [3.0, 1.0, 6.0, 4.0]);
        assert_eq!(s.actions(), Some(&[0, 1][..]));
        assert_eq!(s.source(), "f.csv");
        assert!(t.select_columns(&[3]).is_err());
    }
    #[test]
    fn shapes_are_checked() {
        assert!(Trajectory::from_rows(2, vec![1.0, 2.0, 3.0], None).is_err());
        assert!(Trajectory::from_rows(1, vec![f64::NAN], None).is_err());
        assert!(Trajectory::from_rows(1, vec![1.0, 2.0], Some(vec![0])).is_err());
        let t = Trajectory::from_rows(2, vec![1.0, 2.0, 3.0, 4.0], Some(vec![0, 1])).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t.state(1), &[3.0, 4.0]);
        assert_eq!(t.action(1), Some(1));
        assert_eq!(t.slice(1..2).state(0), &[3.0, 4.0]);
    }
    #[test]
    fn json_round_trip() {
        let t = Trajectory::from_rows(2, vec![1.0, 2.0, 3.0, 4.0], Some(vec![0, 1])).unwrap();
        let s = serde_json::to_string(&t).unwrap();
        assert!(s.contains("\"states\":[[1.0,2.0],[3.0,4.0]]"), "{s}");
        let back: Trajectory = serde_json::from_str(&s).unwrap();
        assert_eq!(back, t);
    }
}
