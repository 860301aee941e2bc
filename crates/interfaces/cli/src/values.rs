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
