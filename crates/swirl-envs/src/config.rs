//! The serde configuration of a domain: what the command line and the
//! experiment runner use to name a domain, override its parameters and
//! build its environment, model, demonstrations and drawing.
//!
//! ```
//! use swirl_envs::DomainConfig;
//! let mut c = DomainConfig::from_name("pp-po").unwrap();
//! c.set("noise", "0").unwrap();
//! let mut env = c.build_env().unwrap();
//! assert_eq!(env.obs_dim(), 3);
//! assert!(c.set("speed", "1").unwrap_err().to_string().contains("valid keys"));
//! ```
use serde::{Deserialize, Serialize};
use swirl_core::{EllipsoidRegion, Env, Model, Trajectory};

use crate::acrobot::{Acrobot, AcrobotModel, AcrobotParams};
use crate::cutting::{Cutting, CuttingDemoParams, CuttingParams, cutting_demos};
use crate::error::{EnvError, Result};
use crate::grid::{
    GRIDWORLD_MAP, GRIDWORLD2_MAP, GridDemoParams, GridMap, GridParams, GridWorld, TWO_BRIDGES_MAP,
    grid_demos,
};
use crate::parking::{Parking, ParkingModel, ParkingParams, ParkingVariant};
use crate::rrt::RrtParams;

/// One domain of the paper with its parameters.
///
/// Serialized externally tagged, e.g. in RON `PpFo((noise: 0.1))` or in
/// JSON `{"PpFo": {"noise": 0.1}}`; every field has a default, unknown
/// fields are rejected.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum DomainConfig {
    /// `gridworld`: the paper's Figure 1 GridWorld.
    GridWorld(GridParams),
    /// `gridworld2`: the 11×10 grid with pits.
    GridWorld2(GridParams),
    /// `two-bridges`: short unsafe bridge, long safe bridge.
    TwoBridges(GridParams),
    /// `pp-fo`: Parallel Parking, full observation.
    PpFo(ParkingParams),
    /// `pp-po`: Parallel Parking, speed hidden.
    PpPo(ParkingParams),
    /// `pp-transfer`: Parallel Parking with a steering bias to the left.
    PpTransfer(ParkingParams),
    /// `acrobot`: Gymnasium's Acrobot-v1 with the delayed 0/1 reward.
    Acrobot(AcrobotParams),
    /// `cutting`: line following (Table 2).
    Cutting(CuttingParams),
}

const NAMES: &[&str] = &[
    "gridworld",
    "gridworld2",
    "two-bridges",
    "pp-fo",
    "pp-po",
    "pp-transfer",
    "acrobot",
    "cutting",
];

/// Every domain name, in a fixed order.
pub fn names() -> &'static [&'static str] {
    NAMES
}

impl DomainConfig {
    /// The configuration of a domain with its default parameters.
    pub fn from_name(name: &str) -> Result<DomainConfig> {
        Ok(match name {
            "gridworld" => DomainConfig::GridWorld(GridParams::default()),
            "gridworld2" => DomainConfig::GridWorld2(GridParams::default()),
            "two-bridges" => DomainConfig::TwoBridges(GridParams::default()),
            "pp-fo" => DomainConfig::PpFo(ParkingParams::default()),
            "pp-po" => DomainConfig::PpPo(ParkingParams::default()),
            "pp-transfer" => DomainConfig::PpTransfer(ParkingParams::default()),
            "acrobot" => DomainConfig::Acrobot(AcrobotParams::default()),
            "cutting" => DomainConfig::Cutting(CuttingParams::default()),
            other => return Err(EnvError::UnknownDomain(other.to_string())),
        })
    }

    /// Every domain name (same as [`names`]).
    pub fn names() -> &'static [&'static str] {
        NAMES
    }

    /// The domain name of this configuration.
    pub fn name(&self) -> &'static str {
        match self {
            DomainConfig::GridWorld(_) => "gridworld",
            DomainConfig::GridWorld2(_) => "gridworld2",
            DomainConfig::TwoBridges(_) => "two-bridges",
            DomainConfig::PpFo(_) => "pp-fo",
            DomainConfig::PpPo(_) => "pp-po",
            DomainConfig::PpTransfer(_) => "pp-transfer",
            DomainConfig::Acrobot(_) => "acrobot",
            DomainConfig::Cutting(_) => "cutting",
        }
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        match self {
            DomainConfig::GridWorld(p)
            | DomainConfig::GridWorld2(p)
            | DomainConfig::TwoBridges(p) => p.validate(),
            DomainConfig::PpFo(p) | DomainConfig::PpPo(p) | DomainConfig::PpTransfer(p) => {
                p.validate()
            }
            DomainConfig::Acrobot(p) => p.validate(),
            DomainConfig::Cutting(p) => p.validate(),
        }
    }

    fn params_json(&self) -> serde_json::Value {
        let v = match self {
            DomainConfig::GridWorld(p)
            | DomainConfig::GridWorld2(p)
            | DomainConfig::TwoBridges(p) => serde_json::to_value(p),
            DomainConfig::PpFo(p) | DomainConfig::PpPo(p) | DomainConfig::PpTransfer(p) => {
                serde_json::to_value(p)
            }
            DomainConfig::Acrobot(p) => serde_json::to_value(p),
            DomainConfig::Cutting(p) => serde_json::to_value(p),
        };
        v.expect("params serialize to JSON")
    }

    /// The parameter names of this domain (the keys `set` accepts).
    pub fn keys(&self) -> Vec<String> {
        let mut k: Vec<String> = self
            .params_json()
            .as_object()
            .map(|o| o.keys().cloned().collect())
            .unwrap_or_default();
        k.sort();
        k
    }

    /// Override one parameter from text (`--set key=value`). Numbers,
    /// `true`/`false`, `none` (an optional parameter's default) and text
    /// are accepted. `noise=0` switches the noise off on every domain.
    /// The result is validated.
    pub fn set(&mut self, key: &str, value: &str) -> Result<()> {
        let mut json = self.params_json();
        let obj = json.as_object_mut().expect("params are a struct");
        if !obj.contains_key(key) {
            return Err(EnvError::UnknownKey {
                domain: self.name().to_string(),
                key: key.to_string(),
                valid: self.keys().join(", "),
            });
        }
        let v = value.trim();
        let parsed = if v.eq_ignore_ascii_case("none") || v.eq_ignore_ascii_case("null") {
            serde_json::Value::Null
        } else if let Ok(b) = v.parse::<bool>() {
            serde_json::Value::Bool(b)
        } else if let Ok(i) = v.parse::<u64>() {
            serde_json::Value::from(i)
        } else if let Ok(i) = v.parse::<i64>() {
            serde_json::Value::from(i)
        } else if let Ok(f) = v.parse::<f64>() {
            if !f.is_finite() {
                return Err(EnvError::param(
                    key,
                    format!("`{v}` is not a finite number"),
                ));
            }
            serde_json::Value::from(f)
        } else {
            serde_json::Value::String(v.to_string())
        };
        obj.insert(key.to_string(), parsed);
        let bad = |e: serde_json::Error| EnvError::param(key, format!("`{v}`: {e}"));
        let new = match self {
            DomainConfig::GridWorld(_) => {
                DomainConfig::GridWorld(serde_json::from_value(json).map_err(bad)?)
            }
            DomainConfig::GridWorld2(_) => {
                DomainConfig::GridWorld2(serde_json::from_value(json).map_err(bad)?)
            }
            DomainConfig::TwoBridges(_) => {
                DomainConfig::TwoBridges(serde_json::from_value(json).map_err(bad)?)
            }
            DomainConfig::PpFo(_) => DomainConfig::PpFo(serde_json::from_value(json).map_err(bad)?),
            DomainConfig::PpPo(_) => DomainConfig::PpPo(serde_json::from_value(json).map_err(bad)?),
            DomainConfig::PpTransfer(_) => {
                DomainConfig::PpTransfer(serde_json::from_value(json).map_err(bad)?)
            }
            DomainConfig::Acrobot(_) => {
                DomainConfig::Acrobot(serde_json::from_value(json).map_err(bad)?)
            }
            DomainConfig::Cutting(_) => {
                DomainConfig::Cutting(serde_json::from_value(json).map_err(bad)?)
            }
        };
        new.validate()?;
        *self = new;
        Ok(())
    }

    /// The grid map of a grid domain (its `map` file, else the built-in one).
    pub fn grid_map(&self) -> Result<Option<GridMap>> {
        let (p, builtin, name) = match self {
            DomainConfig::GridWorld(p) => (p, GRIDWORLD_MAP, "swirl-envs/maps/gridworld.txt"),
            DomainConfig::GridWorld2(p) => (p, GRIDWORLD2_MAP, "swirl-envs/maps/gridworld2.txt"),
            DomainConfig::TwoBridges(p) => (p, TWO_BRIDGES_MAP, "swirl-envs/maps/two-bridges.txt"),
            _ => return Ok(None),
        };
        Ok(Some(match &p.map {
            Some(m) if m.starts_with("builtin:") => {
                let key = &m["builtin:".len()..];
                let text = match key {
                    "gridworld" => GRIDWORLD_MAP,
                    "gridworld2" => GRIDWORLD2_MAP,
                    "gridworld2-strict" => crate::grid::GRIDWORLD2_STRICT_MAP,
                    "two-bridges" => TWO_BRIDGES_MAP,
                    _ => {
                        return Err(EnvError::param(
                            "map",
                            format!(
                                "unknown built-in map `{m}`: expected builtin:gridworld, builtin:gridworld2, builtin:gridworld2-strict or builtin:two-bridges"
                            ),
                        ));
                    }
                };
                GridMap::parse(text, &format!("swirl-envs/maps/{key}.txt"))?
            }
            Some(path) => GridMap::from_file(std::path::Path::new(path))?,
            None => GridMap::parse(builtin, name)?,
        }))
    }

    /// The parking parameters, on a parking domain.
    pub fn parking_params(&self) -> Option<&ParkingParams> {
        self.parking().map(|(_, p)| p)
    }

    fn parking(&self) -> Option<(ParkingVariant, &ParkingParams)> {
        match self {
            DomainConfig::PpFo(p) => Some((ParkingVariant::FullObs, p)),
            DomainConfig::PpPo(p) => Some((ParkingVariant::PartialObs, p)),
            DomainConfig::PpTransfer(p) => Some((ParkingVariant::Transfer, p)),
            _ => None,
        }
    }

    fn grid_params(&self) -> Option<&GridParams> {
        match self {
            DomainConfig::GridWorld(p)
            | DomainConfig::GridWorld2(p)
            | DomainConfig::TwoBridges(p) => Some(p),
            _ => None,
        }
    }

    /// Build the environment (seed it with `reset(Some(seed))`).
    pub fn build_env(&self) -> Result<Box<dyn Env>> {
        self.validate()?;
        if let Some(p) = self.grid_params() {
            let map = self.grid_map()?.expect("grid domain");
            return Ok(Box::new(GridWorld::new(self.name(), map, p.clone())?));
        }
        if let Some((v, p)) = self.parking() {
            return Ok(Box::new(Parking::new(v, p)?));
        }
        match self {
            DomainConfig::Acrobot(p) => Ok(Box::new(Acrobot::new(p)?)),
            DomainConfig::Cutting(p) => Ok(Box::new(Cutting::new(p)?)),
            _ => unreachable!("every domain builds an environment"),
        }
    }

    /// Build the dynamics model, for domains whose dynamics the paper treats as known.
    pub fn build_model(&self) -> Result<Option<Box<dyn Model>>> {
        self.validate()?;
        if let Some(p) = self.grid_params() {
            let map = self.grid_map()?.expect("grid domain");
            return Ok(Some(Box::new(
                GridWorld::new(self.name(), map, p.clone())?.model(),
            )));
        }
        if let Some((v, p)) = self.parking() {
            return Ok(Some(Box::new(ParkingModel::new(v, p)?)));
        }
        match self {
            DomainConfig::Acrobot(p) => Ok(Some(Box::new(AcrobotModel::new(p)?))),
            _ => Ok(None),
        }
    }

    /// `n` demonstrations from the domain's demonstrator, seeded.
    pub fn demonstrate(&self, n: usize, seed: u64) -> Result<Vec<Trajectory>> {
        self.validate()?;
        if self.grid_params().is_some() {
            let map = self.grid_map()?.expect("grid domain");
            return grid_demos(&map, n, seed, &GridDemoParams::default());
        }
        if let Some((v, p)) = self.parking() {
            return crate::demos::parking_demos(v, p, n, seed, &RrtParams::default());
        }
        match self {
            DomainConfig::Cutting(p) => cutting_demos(p, n, seed, &CuttingDemoParams::default()),
            DomainConfig::Acrobot(_) => Err(EnvError::Demo(
                "acrobot demonstrations are rollouts of a trained policy: train one (Q-learning) and sample it with swirl_envs::demos::rollout_demos".into(),
            )),
            _ => unreachable!("every domain has a demonstrator"),
        }
    }

    /// An SVG drawing of the domain with `demos` drawn on it and `regions`
    /// projected on the drawing's two axes.
    pub fn render_svg(&self, demos: &[Trajectory], regions: &[EllipsoidRegion]) -> String {
        crate::render::render(self, demos, regions)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_builds() {
        for &n in names() {
            let c = DomainConfig::from_name(n).unwrap();
            assert_eq!(c.name(), n);
            let mut e = c.build_env().unwrap();
            assert_eq!(e.name(), n);
            e.reset(Some(1));
            assert_eq!(e.observation().len(), e.obs_dim());
        }
        assert!(
            DomainConfig::from_name("nope")
                .unwrap_err()
                .to_string()
                .contains("known domains")
        );
    }

    #[test]
    fn set_overrides_and_rejects() {
        let mut c = DomainConfig::from_name("gridworld").unwrap();
        c.set("noise", "0").unwrap();
        c.set("max_steps", "10").unwrap();
        assert_eq!(
            c,
            DomainConfig::GridWorld(GridParams {
                noise: 0.0,
                max_steps: 10,
                ..Default::default()
            })
        );
        let e = c.set("nosie", "0").unwrap_err().to_string();
        assert!(
            e.contains("`nosie`") && e.contains("valid keys: goal_reward, map, max_steps, noise"),
            "{e}"
        );
        let e = c.set("noise", "2").unwrap_err().to_string();
        assert!(e.contains("noise"), "{e}");
        let e = c.set("max_steps", "abc").unwrap_err().to_string();
        assert!(e.starts_with("invalid parameter `max_steps`"), "{e}");
        let mut p = DomainConfig::from_name("pp-transfer").unwrap();
        p.set("left_bias", "3").unwrap();
        p.set("left_bias", "none").unwrap();
        assert_eq!(p, DomainConfig::PpTransfer(ParkingParams::default()));
    }

    #[test]
    fn serde_round_trip_rejects_unknown_fields() {
        let c = DomainConfig::PpFo(ParkingParams::default());
        let s = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<DomainConfig>(&s).unwrap(), c);
        let c: DomainConfig = serde_json::from_str(r#"{"GridWorld": {"noise": 0.2}}"#).unwrap();
        assert_eq!(
            c,
            DomainConfig::GridWorld(GridParams {
                noise: 0.2,
                ..Default::default()
            })
        );
        assert!(serde_json::from_str::<DomainConfig>(r#"{"GridWorld": {"nois": 0.2}}"#).is_err());
        let r: DomainConfig = ron::from_str("PpPo((noise: 0.0))").unwrap();
        assert_eq!(
            r,
            DomainConfig::PpPo(ParkingParams {
                noise: 0.0,
                ..Default::default()
            })
        );
    }

    #[test]
    fn noise_zero_makes_every_domain_deterministic() {
        for &n in names() {
            let mut c = DomainConfig::from_name(n).unwrap();
            c.set("noise", "0").unwrap();
            let run = |seed: u64| {
                let mut e = c.build_env().unwrap();
                e.reset(Some(1));
                let s0 = e.state().to_vec();
                let mut e2 = c.build_env().unwrap();
                e2.reset(Some(seed));
                e2.set_state(&s0).unwrap();
                let mut out = Vec::new();
                for t in 0..50 {
                    let o = e2.step((t * 7 + 3) % e2.n_actions());
                    out.extend_from_slice(e2.state());
                    if o.terminated || o.truncated {
                        break;
                    }
                }
                out
            };
            assert_eq!(run(2), run(99), "{n}");
        }
    }

    #[test]
    fn models_exist_where_the_paper_uses_them() {
        for &n in names() {
            let c = DomainConfig::from_name(n).unwrap();
            let m = c.build_model().unwrap();
            assert_eq!(m.is_some(), n != "cutting", "{n}");
        }
        let m = DomainConfig::from_name("gridworld")
            .unwrap()
            .build_model()
            .unwrap()
            .unwrap();
        m.tabular().unwrap().validate().unwrap();
    }
}
