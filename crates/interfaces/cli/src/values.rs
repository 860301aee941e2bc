//! Joint values given as JSON on the command line: an object from AMBF joint name to value
//! (absent joints are 0), or an array in model order.
use ambf_model::Model;
use serde_json::Value;

/// Parses `text` into one value per model coordinate; `what` names the option in messages.
pub fn joint_values(model: &Model, text: Option<&str>, what: &str) -> Result<Vec<f64>, String> {
    let mut out = vec![0.0; model.nv];
    let Some(text) = text else { return Ok(out) };
    let value: Value = serde_json::from_str(text)
        .map_err(|e| format!("--{what}: not valid JSON ({e}): {text}"))?;
    from_value(model, &value, what, &mut out)?;
    Ok(out)
}

/// Fills `out` from a JSON object (name → number) or array (model order).
pub fn from_value(model: &Model, value: &Value, what: &str, out: &mut [f64]) -> Result<(), String> {
    let number = |v: &Value, name: &str| -> Result<f64, String> {
        let x = v
            .as_f64()
            .ok_or_else(|| format!("{what}: the value of '{name}' is not a number: {v}"))?;
        if !x.is_finite() {
            return Err(format!("{what}: the value of '{name}' is not finite"));
        }
        Ok(x)
    };
    match value {
        Value::Object(map) => {
            for (name, v) in map {
                let k = model.joint_index(name).ok_or_else(|| {
                    let names: Vec<&str> = model.joint_names().collect();
                    format!(
                        "{what}: unknown joint '{name}'; the model's joints are: {}",
                        names.join(", ")
                    )
                })?;
                out[k] = number(v, name)?;
            }
            Ok(())
        }
        Value::Array(items) => {
            if items.len() != model.nv {
                return Err(format!(
                    "{what}: {} values given, the model has {} joints ({})",
                    items.len(),
                    model.nv,
                    model.joint_names().collect::<Vec<_>>().join(", ")
                ));
            }
            for (k, v) in items.iter().enumerate() {
                out[k] = number(v, &format!("#{k}"))?;
            }
            Ok(())
        }
        _ => Err(format!(
            "{what}: expected a JSON object {{\"joint name\": value}} or an array, got {value}"
        )),
    }
}

/// Refuses a result that is not finite (a NaN or ∞ would print as `null` or `NaN` and exit 0):
/// the error names the result, the first joint (of `names`, one per entry or per row) where it
/// fails, and what made it so — the
/// largest input given, the gravity and the model's mass range, whichever overflows.
pub fn ensure_finite(
    model: &Model,
    what: &str,
    values: &[f64],
    names: &[&str],
    inputs: &[(&str, &[f64])],
) -> Result<(), String> {
    let Some(k) = values.iter().position(|v| !v.is_finite()) else {
        return Ok(());
    };
    // One name per entry, or per row of a matrix in nalgebra's column-major order.
    let at = match names.len() {
        0 => String::new(),
        n => format!(" at '{}'", names[k % n]),
    };
    let mut causes = Vec::new();
    for (name, v) in inputs {
        if let Some((i, x)) = v
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        {
            if x.abs() > 1e6 {
                let j = model.joint_names().nth(i).unwrap_or("?");
                causes.push(format!("{name}['{j}'] = {x:e}"));
            }
        }
    }
    let g = model.gravity.amax();
    if g > 1e6 {
        causes.push(format!("a gravity component of {g:e} m/s²"));
    }
    let masses = model.inertias.iter().skip(1).map(|i| i.mass);
    let (lo, hi) = masses.fold((f64::INFINITY, 0.0_f64), |(lo, hi), m| {
        (if m > 0.0 { lo.min(m) } else { lo }, hi.max(m))
    });
    if hi > 1e12 || lo < 1e-12 {
        causes.push(format!("link masses from {lo:e} to {hi:e} kg"));
    }
    let why = if causes.is_empty() {
        "the inputs and the model overflow f64".to_string()
    } else {
        format!("from {}", causes.join(", "))
    };
    Err(format!(
        "{what} is not finite (first{at}: {}): {why}",
        values[k]
    ))
}
