//! The task frame of each trial and the record of what was done to the
//! data before the analysis (JSON `task_frames` and `preprocessing`;
//! docs/task-frame.md).
//!
//! Convention (the same as `[transform]` of docs/recording-format.md): a
//! [`Transform`] maps the recording frame W into the task frame T,
//! `p_T = R_TW · p_W + p_TW`, with `R_TW` a unit quaternion
//! `[w, x, y, z]` (scalar first) and `p_TW` in metres.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};

use crate::report::num;

/// Rotation vector (axis × angle, angle in [0, π]) of `q`: the quaternion
/// logarithm `r = v · 2 atan2(|v|, w) / |v|` taken on the hemisphere
/// `w ≥ 0` (accurate for small and large angles alike; `0` for the
/// identity). Used by the recorded reader and the task-frame stage.
#[inline]
pub fn rotvec(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let mut c = *q.quaternion();
    if c.w < 0.0 {
        c = -c;
    }
    let v = c.vector();
    let n = v.norm();
    if n == 0.0 {
        return Vector3::zeros();
    }
    v * (2.0 * n.atan2(c.w) / n)
}

/// A rigid transform recording frame → task frame:
/// `p_T = R_TW · p_W + p_TW`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// `R_TW` as a unit quaternion `[w, x, y, z]`.
    pub rotation: [f64; 4],
    /// `p_TW`, m.
    pub translation: [f64; 3],
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        rotation: [1.0, 0.0, 0.0, 0.0],
        translation: [0.0; 3],
    };

    /// From a rotation and a translation.
    pub fn new(r: &UnitQuaternion<f64>, p: &Vector3<f64>) -> Transform {
        let q = r.quaternion();
        Transform {
            rotation: [q.w, q.i, q.j, q.k],
            translation: [p.x, p.y, p.z],
        }
    }

    /// `R_TW`.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        let [w, x, y, z] = self.rotation;
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
    }

    /// `p_TW`.
    pub fn translation(&self) -> Vector3<f64> {
        Vector3::from(self.translation)
    }

    /// The rotation angle of `R_TW`, degrees.
    pub fn angle_deg(&self) -> f64 {
        self.rotation().angle().to_degrees()
    }

    /// `{"rotation": [w, x, y, z], "translation": [x, y, z]}`.
    pub fn to_json(&self) -> Value {
        json!({
            "rotation": self.rotation.iter().map(|v| num(*v)).collect::<Vec<_>>(),
            "translation": self.translation.iter().map(|v| num(*v)).collect::<Vec<_>>(),
        })
    }
}

/// How sure an estimated task frame is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrameConfidence {
    /// Angle between the normal from the contact force and the normal of
    /// the motion's best-fit plane, degrees.
    pub normal_angle_deg: f64,
    /// Angle between the force normal and the mean tool axis, degrees
    /// (where the tool orientation is recorded).
    pub tool_axis_angle_deg: Option<f64>,
    /// Fraction of the samples in contact.
    pub contact_fraction: f64,
    /// RMS distance of the in-contact positions from their plane, m.
    pub plane_rms_m: f64,
    /// Ratio of the motion's second to third principal spread (how well a
    /// plane is defined; large is good).
    pub planarity: f64,
}

/// The task frame of one trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskFrameInfo {
    /// The trial.
    pub trial: String,
    /// The plugin that set it (`given`, `estimate`).
    pub plugin: String,
    /// Recording → task, applied by the stage (identity for `given`: the
    /// data source's own frame or `[transform]`).
    pub transform: Transform,
    /// The reference orientation the rotational axes are relative to
    /// (`R_ref`, in the task frame), where they are.
    pub reference_orientation: Option<[f64; 4]>,
    /// Confidence figures of an estimated frame.
    pub confidence: Option<FrameConfidence>,
}

impl TaskFrameInfo {
    /// The JSON object of `task_frames.<trial>`.
    pub fn to_json(&self) -> Value {
        let mut m = match self.transform.to_json() {
            Value::Object(m) => m,
            _ => Map::new(),
        };
        m.insert("plugin".into(), json!(self.plugin));
        m.insert("angle_deg".into(), num(self.transform.angle_deg()));
        m.insert(
            "reference_orientation".into(),
            self.reference_orientation.map_or(Value::Null, |q| {
                json!(q.iter().map(|v| num(*v)).collect::<Vec<_>>())
            }),
        );
        if let Some(c) = &self.confidence {
            m.insert("normal_angle_deg".into(), num(c.normal_angle_deg));
            m.insert(
                "tool_axis_angle_deg".into(),
                c.tool_axis_angle_deg.map_or(Value::Null, num),
            );
            m.insert("contact_fraction".into(), num(c.contact_fraction));
            m.insert("plane_rms_m".into(), num(c.plane_rms_m));
            m.insert("planarity".into(), num(c.planarity));
        }
        Value::Object(m)
    }
}

/// The F/T bias that was subtracted from a trial's raw force columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BiasRecord {
    /// `window` (mean over a rest window) or `offsets` (given values).
    pub method: String,
    /// The rest window `[t0, t1]`, s, for `window`.
    pub window: Option<[f64; 2]>,
    /// The values subtracted: `fx fy fz` and, where present, `tx ty tz`,
    /// in the frame the columns were recorded in.
    pub values: Vec<f64>,
    /// Where it was set (file, line, key).
    pub at: String,
}

/// Samples a stream has that the analysis does not use.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Dropped {
    /// `motion`, `force` or `emg`.
    pub stream: String,
    /// How many samples.
    pub samples: usize,
    /// Why.
    pub reason: String,
}

/// What was done to one trial's data before the analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Preprocessing {
    /// The trial.
    pub trial: String,
    /// Where it came from.
    pub source: String,
    /// The frame the force columns were recorded in (`task`,
    /// `recording`, `sensor`).
    pub force_frame: String,
    /// How the orientation was recorded (`rotvec`, `quaternion`), where it
    /// was.
    pub orientation: Option<String>,
    /// The rotations applied, in order, one sentence each.
    pub rotations: Vec<String>,
    /// The bias subtracted, where one was.
    pub bias: Option<BiasRecord>,
    /// The fixed recording → task transform of the source (`[transform]`),
    /// where given.
    pub transform: Option<Transform>,
    /// The transform of the task-frame stage, where it applied one.
    pub task_frame: Option<Transform>,
    /// Samples the analysis does not use.
    pub dropped: Vec<Dropped>,
}

impl Preprocessing {
    /// The record of a trial taken as it came: task-frame forces, nothing
    /// rotated, no bias.
    pub fn untouched(trial: &crate::trial::Trial) -> Preprocessing {
        Preprocessing {
            trial: trial.name.clone(),
            source: trial.source.display().to_string(),
            force_frame: "task".into(),
            orientation: trial.motion.column("rx").map(|_| "rotvec".to_string()),
            rotations: Vec::new(),
            bias: None,
            transform: None,
            task_frame: None,
            dropped: Vec::new(),
        }
    }

    /// The JSON object of `preprocessing.<trial>` (the serde form with
    /// non-finite numbers as in the rest of the report).
    pub fn to_json(&self) -> Value {
        json!({
            "source": self.source,
            "force_frame": self.force_frame,
            "orientation": self.orientation,
            "rotations": self.rotations,
            "bias": self.bias.as_ref().map_or(Value::Null, |b| json!({
                "method": b.method,
                "window": b.window.map_or(Value::Null, |w| json!([num(w[0]), num(w[1])])),
                "values": b.values.iter().map(|v| num(*v)).collect::<Vec<_>>(),
                "at": b.at,
            })),
            "transform": self.transform.as_ref().map_or(Value::Null, Transform::to_json),
            "task_frame": self.task_frame.as_ref().map_or(Value::Null, Transform::to_json),
            "dropped": self.dropped.iter().map(|d| json!({
                "stream": d.stream, "samples": d.samples, "reason": d.reason,
            })).collect::<Vec<_>>(),
        })
    }

    /// Reads back [`Preprocessing::to_json`] of trial `trial`.
    pub fn from_json(trial: &str, v: &Value) -> Option<Preprocessing> {
        let f = |v: &Value| v.as_f64();
        let tr = |v: &Value| -> Option<Transform> {
            let r: Vec<f64> = v["rotation"].as_array()?.iter().filter_map(f).collect();
            let p: Vec<f64> = v["translation"].as_array()?.iter().filter_map(f).collect();
            Some(Transform {
                rotation: r.try_into().ok()?,
                translation: p.try_into().ok()?,
            })
        };
        Some(Preprocessing {
            trial: trial.to_string(),
            source: v["source"].as_str()?.to_string(),
            force_frame: v["force_frame"].as_str()?.to_string(),
            orientation: v["orientation"].as_str().map(str::to_string),
            rotations: v["rotations"]
                .as_array()?
                .iter()
                .filter_map(|s| s.as_str().map(str::to_string))
                .collect(),
            bias: match &v["bias"] {
                Value::Null => None,
                b => Some(BiasRecord {
                    method: b["method"].as_str()?.to_string(),
                    window: b["window"]
                        .as_array()
                        .and_then(|w| Some([w.first()?.as_f64()?, w.get(1)?.as_f64()?])),
                    values: b["values"].as_array()?.iter().filter_map(f).collect(),
                    at: b["at"].as_str()?.to_string(),
                }),
            },
            transform: tr(&v["transform"]),
            task_frame: tr(&v["task_frame"]),
            dropped: v["dropped"]
                .as_array()?
                .iter()
                .map(|d| {
                    Some(Dropped {
                        stream: d["stream"].as_str()?.to_string(),
                        samples: d["samples"].as_u64()? as usize,
                        reason: d["reason"].as_str()?.to_string(),
                    })
                })
                .collect::<Option<Vec<_>>>()?,
        })
    }
}

/// Samples of each stream outside the time span common to all streams of
/// the trial (the analysis uses only that span).
pub fn outside_common_span(trial: &crate::trial::Trial) -> Vec<Dropped> {
    let (a, b) = trial.common_span();
    let mut out = Vec::new();
    let mut count = |name: &str, t: &[f64]| {
        let n = t.iter().filter(|&&x| x < a || x > b).count();
        if n > 0 {
            out.push(Dropped {
                stream: name.to_string(),
                samples: n,
                reason: format!(
                    "outside [{}, {}] s, the span all streams cover",
                    crate::report::fmt_num(a),
                    crate::report::fmt_num(b)
                ),
            });
        }
    };
    count("motion", &trial.motion.t);
    count("force", &trial.force.t);
    if let Some(e) = &trial.emg {
        count("emg", &e.stream.t);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preprocessing_round_trips_through_json() {
        let p = Preprocessing {
            trial: "t1".into(),
            source: "data/t1".into(),
            force_frame: "sensor".into(),
            orientation: Some("quaternion".into()),
            rotations: vec!["force: R_WS(t) (slerp)".into()],
            bias: Some(BiasRecord {
                method: "window".into(),
                window: Some([0.0, 0.5]),
                values: vec![1.5, -0.25, 4.0],
                at: "t1/trial.toml:7 (`bias.window`)".into(),
            }),
            transform: Some(Transform {
                rotation: [0.5, 0.5, 0.5, 0.5],
                translation: [0.1, -0.2, 0.3],
            }),
            task_frame: Some(Transform::IDENTITY),
            dropped: vec![Dropped {
                stream: "force".into(),
                samples: 12,
                reason: "outside".into(),
            }],
        };
        let text = serde_json::to_string(&p.to_json()).unwrap();
        let back = Preprocessing::from_json("t1", &serde_json::from_str(&text).unwrap()).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn transform_json_and_angle() {
        let r = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.5));
        let t = Transform::new(&r, &Vector3::new(1.0, 2.0, 3.0));
        assert!((t.angle_deg() - 0.5f64.to_degrees()).abs() < 1e-12);
        assert_eq!(t.to_json()["translation"], json!([1.0, 2.0, 3.0]));
        assert!((t.rotation().angle_to(&r)).abs() < 1e-12);
    }
}
