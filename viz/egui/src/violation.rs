//! `ploc verify`'s first broken rule as a breakpoint: read from its `--json` report, the debugger
//! opens at the step and iteration it names, selects the node, and keeps a breakpoint there
//! (`ploc-debugger TRACE --violation REPORT.json`, or `ploc debug TRACE --violation REPORT.json`).

use serde_json::Value;

use crate::session::Session;
use crate::steps::{self, Step};

#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    pub rule: String,
    pub step: String,
    pub iteration: Option<usize>,
    pub slot: Option<usize>,
    pub node: Option<usize>,
    pub text: String,
}

/// The violation of a `ploc verify --json` report (the whole report, or its `violation` object); None when it conforms.
pub fn parse(text: &str) -> Result<Option<Violation>, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not a ploc verify --json report ({e})"))?;
    let v = if v.get("rule").is_some() { &v } else { v.get("violation").ok_or("no \"violation\" entry: not a ploc verify --json report")? };
    if v.is_null() {
        return Ok(None);
    }
    let num = |key: &str| v.get(key).and_then(Value::as_u64).map(|x| x as usize);
    let text_of = |key: &str| v.get(key).and_then(Value::as_str).map(String::from);
    Ok(Some(Violation {
        rule: text_of("rule").ok_or("the violation has no rule")?,
        step: text_of("step").ok_or("the violation has no step")?,
        iteration: num("iteration"),
        slot: num("slot"),
        node: num("node"),
        text: text_of("text").unwrap_or_default(),
    }))
}

impl Violation {
    /// The step to open at: the rule's step in its iteration; the morton_codes step for a rule about
    /// the input or the frame; the collapse (else the last step) for one about the final BVH.
    pub fn step(&self) -> Option<Step> {
        let name = match self.step.as_str() {
            "boxes" | "input" => "morton_codes".to_string(),
            "bvh" => "collapse".to_string(),
            s => s.to_string(),
        };
        let spelled = match self.iteration {
            Some(k) => format!("{name}:{k}"),
            None => name,
        };
        steps::parse(&spelled).ok()
    }

    /// Open the session there: jump, select the node, set a breakpoint on it (or its iteration), say why.
    pub fn apply(&self, session: &mut Session) -> Result<(), String> {
        let last = session.step_count().saturating_sub(1);
        match self.step() {
            Some(step) => {
                if let Err(e) = session.jump_to_step(step) {
                    if self.step != "bvh" {
                        return Err(format!("the violation's step: {e}"));
                    }
                    session.go_to(last);  // no collapse: the final tree is the last step's
                }
            }
            None => session.go_to(last),
        }
        if let Some(node) = self.node {
            session.select(Some(node));
            session.breakpoints.nodes.insert(node);
        } else if let Some(k) = self.iteration {
            session.breakpoints.iterations.insert(k);
        }
        session.status = format!("ploc verify: {}", if self.text.is_empty() { &self.rule } else { &self.text });
        Ok(())
    }
}
