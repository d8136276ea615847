//! What a plugin declares about itself: ports and parameters (read by `vtt plugins`/`check`).

use serde::{Deserialize, Serialize};

/// How long a node lives in a graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Lifetime {
    /// Does its work and exits 0; the graph is done when every task has exited.
    Task,
    /// Publishes or serves until the launcher stops it (terrain, statics).
    Service,
}

/// One port of a plugin.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PortDecl {
    /// Port name, unique within the plugin.
    pub name: String,
    /// Wire type name (`vtt::...`); an input connects to an output of the same type.
    pub message: String,
    /// Messaging pattern: `publish-subscribe` or `request-response`.
    pub pattern: String,
    /// One line on what flows through the port.
    pub doc: String,
    /// An input the node works without: left unconnected when the graph has no producer.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub optional: bool,
}

impl PortDecl {
    /// A publish-subscribe port.
    pub fn topic(name: &str, message: &str, doc: &str) -> Self {
        Self {
            name: name.into(),
            message: message.into(),
            pattern: "publish-subscribe".into(),
            doc: doc.into(),
            optional: false,
        }
    }

    /// This input, left unconnected when the graph has no producer of it.
    pub fn optional(self) -> Self {
        Self {
            optional: true,
            ..self
        }
    }

    /// A request-response port (`message` names the request type).
    pub fn service(name: &str, message: &str, doc: &str) -> Self {
        Self {
            name: name.into(),
            message: message.into(),
            pattern: "request-response".into(),
            doc: doc.into(),
            optional: false,
        }
    }
}

/// Type of a parameter value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ParamType {
    /// A TOML float (an integer literal is accepted too).
    Float,
    /// A TOML integer.
    Int,
    /// A TOML boolean.
    Bool,
    /// A TOML string.
    String,
}

/// One parameter: name, type, default, range and doc, declared once.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamDecl {
    /// Name under `params` in the graph file.
    pub name: String,
    /// Value type.
    pub ty: ParamType,
    /// Default value (JSON of the same type).
    pub default: serde_json::Value,
    /// Inclusive lower bound for numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Inclusive upper bound for numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Allowed values for strings.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub choices: Vec<String>,
    /// Meaning and unit.
    pub doc: String,
}

impl ParamDecl {
    /// A float parameter in `[min, max]`.
    pub fn float(name: &str, default: f64, min: f64, max: f64, doc: &str) -> Self {
        Self {
            name: name.into(),
            ty: ParamType::Float,
            default: default.into(),
            min: Some(min),
            max: Some(max),
            choices: vec![],
            doc: doc.into(),
        }
    }

    /// An integer parameter in `[min, max]`.
    pub fn int(name: &str, default: i64, min: i64, max: i64, doc: &str) -> Self {
        Self {
            name: name.into(),
            ty: ParamType::Int,
            default: default.into(),
            min: Some(min as f64),
            max: Some(max as f64),
            choices: vec![],
            doc: doc.into(),
        }
    }

    /// A boolean parameter.
    pub fn bool(name: &str, default: bool, doc: &str) -> Self {
        Self {
            name: name.into(),
            ty: ParamType::Bool,
            default: default.into(),
            min: None,
            max: None,
            choices: vec![],
            doc: doc.into(),
        }
    }

    /// A string parameter, restricted to `choices` when not empty.
    pub fn string(name: &str, default: &str, choices: &[&str], doc: &str) -> Self {
        Self {
            name: name.into(),
            ty: ParamType::String,
            default: default.into(),
            min: None,
            max: None,
            choices: choices.iter().map(|s| s.to_string()).collect(),
            doc: doc.into(),
        }
    }

    /// Checks a JSON value against this declaration; `Err` says why it is refused.
    pub fn check(&self, v: &serde_json::Value) -> Result<(), String> {
        let number = match (self.ty, v) {
            (ParamType::Float, serde_json::Value::Number(n)) => n.as_f64(),
            (ParamType::Int, serde_json::Value::Number(n)) if n.is_i64() => n.as_f64(),
            (ParamType::Bool, serde_json::Value::Bool(_)) => None,
            (ParamType::String, serde_json::Value::String(s)) => {
                if !self.choices.is_empty() && !self.choices.iter().any(|c| c == s) {
                    return Err(format!("must be one of {:?}, got {s:?}", self.choices));
                }
                None
            }
            (ty, v) => return Err(format!("expected {ty:?}, got {v}").to_lowercase()),
        };
        if let Some(x) = number {
            if !x.is_finite() {
                return Err(format!("must be finite, got {x}"));
            }
            if let Some(lo) = self.min {
                if x < lo {
                    return Err(format!("must be >= {lo}, got {x}"));
                }
            }
            if let Some(hi) = self.max {
                if x > hi {
                    return Err(format!("must be <= {hi}, got {x}"));
                }
            }
        }
        Ok(())
    }
}

/// Everything a plugin declares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PluginDescriptor {
    /// Plugin name, equal to its executable's name.
    pub name: String,
    /// Kind of plugin (`terrain`, `statics`, `planner`, `mpt`, `viz`): plugins of one kind are
    /// interchangeable.
    pub kind: String,
    /// One line on what it does.
    pub summary: String,
    /// Task or service.
    pub lifetime: Lifetime,
    /// Ports it reads.
    pub inputs: Vec<PortDecl>,
    /// Ports it writes.
    pub outputs: Vec<PortDecl>,
    /// Parameters it accepts under `params`.
    pub params: Vec<ParamDecl>,
}
