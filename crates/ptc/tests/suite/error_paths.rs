//! Every numeric field of every built-in scenario, set to values outside any sensible range: the
//! scenario is either accepted or refused with an error that names the field by its path
//! (`ptc.switching.epsilon`, `initial.q`, ...), never a panic and never an error naming
//! another field or none.

use ptc::scenario::{builtin_names, builtin_text, Scenario};

/// The numeric leaves of `v`, by path (array elements as `path[i]`).
fn leaves(v: &toml::Value, path: &str, out: &mut Vec<String>) {
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push(path.to_string()),
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(x, &p, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, &format!("{path}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// The value at `path` in `v`, mutably.
fn at<'a>(v: &'a mut toml::Value, path: &str) -> &'a mut toml::Value {
    let mut cur = v;
    for part in path.split('.') {
        let (key, idx) = match part.split_once('[') {
            Some((k, rest)) => (
                k,
                rest.split('[')
                    .map(|s| s.trim_end_matches(']').parse::<usize>().unwrap())
                    .collect::<Vec<_>>(),
            ),
            None => (part, vec![]),
        };
        cur = cur.get_mut(key).unwrap();
        for i in idx {
            cur = cur.get_mut(i).unwrap();
        }
    }
    cur
}

/// Constraints between fields: a change of the first may be refused by naming the second, the
/// field whose requirement it breaks.
const RELATED: &[(&str, &str)] = &[
    // the goal must be an equilibrium of the ITC: inside the joint limits less their influence,
    // outside every obstacle's influence; the start must not intersect an obstacle
    ("itc.joint_limits", "itc.goal"),
    ("itc.obstacles", "itc.goal"),
    ("itc.link_segments", "itc.goal"),
    ("itc.link_segments", "initial.q"),
    ("itc.obstacles", "initial.q"),
    // class K1 is a property of the map as a whole (with `ptc.tau`)
    ("ptc.mapping", "ptc.mapping"),
    // the output grid of the span must fit in memory
    ("simulation.t0", "simulation.output_dt"),
    ("simulation.t_end", "simulation.output_dt"),
];

#[test]
fn every_refused_numeric_field_is_named() {
    let bad = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -1e300,
        -1.0,
        0.0,
        1e300,
    ];
    let mut wrong = Vec::new();
    let mut refused = 0;
    let mut tried = 0;
    for name in builtin_names() {
        let text = builtin_text(name).unwrap();
        let doc: toml::Value = toml::from_str(text).unwrap();
        let mut paths = Vec::new();
        leaves(&doc, "", &mut paths);
        for path in &paths {
            for &x in &bad {
                let mut d = doc.clone();
                let slot = at(&mut d, path);
                *slot = match slot {
                    // an integer field gets the nearest integer (or stays a float, which the
                    // parser must refuse naming the field)
                    toml::Value::Integer(_) if x.is_finite() && x.abs() < 9e18 => {
                        toml::Value::Integer(x as i64)
                    }
                    _ => toml::Value::Float(x),
                };
                let Ok(text) = toml::to_string(&d) else {
                    continue;
                };
                tried += 1;
                let r = Scenario::from_toml_str(&text).and_then(|s| s.build().map(|_| ()));
                if let Err(e) = r {
                    refused += 1;
                    let msg = e.to_string();
                    // the field's path without array indices, e.g. `initial.q` for `initial.q[1]`
                    let base: String = path.split('[').next().unwrap().to_string();
                    let related = RELATED
                        .iter()
                        .any(|(changed, named)| base.starts_with(changed) && msg.contains(named));
                    if !msg.contains(&base) && !related {
                        wrong.push(format!("{name}: {path} = {x}: {msg}"));
                    }
                }
            }
        }
    }
    assert!(refused > 0 && tried > refused);
    assert!(
        wrong.is_empty(),
        "{} of {refused} refusals ({tried} tried) do not name their field:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}
