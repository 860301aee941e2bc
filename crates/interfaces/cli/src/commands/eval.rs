//! `ambf-force eval`: batch evaluation at many states, for cross-checks against other
//! libraries (see tests/python/test_pinocchio.py).
use crate::args::ModelArgs;
use crate::values::{ensure_finite, from_value};
use ambf_algorithms::*;
use ambf_spatial::Se3;
use serde_json::{json, Map, Value};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// JSON file `{"states": [{"q": {...}, "qd": {...}, "qdd": {...}, "tau": {...}}, ...]}`
    /// (objects from AMBF joint name to value, or arrays in model order).
    #[arg(long)]
    pub input: PathBuf,
}

/// The keys a state may have; a missing one is zero.
const STATE_KEYS: [&str; 4] = ["q", "qd", "qdd", "tau"];

fn mat4(x: &Se3) -> Value {
    let h = x.to_homogeneous();
    json!((0..4)
        .map(|r| (0..4).map(|c| h[(r, c)]).collect::<Vec<f64>>())
        .collect::<Vec<_>>())
}

fn rows6(j: &nalgebra::Matrix6xX<f64>) -> Value {
    json!((0..6)
        .map(|r| j.row(r).iter().copied().collect::<Vec<f64>>())
        .collect::<Vec<_>>())
}

pub fn run(a: &Args, out: &mut String) -> Result<(), String> {
    let model = a.model.load()?;
    let text = ambf_description::input_file::read_input_text(&a.input)
        .map_err(|e| format!("{}: cannot read the input: {e}", a.input.display()))?;
    let report = evaluate(&model, &text, &a.input.display().to_string())?;
    outln!(out, "{report}");
    Ok(())
}

/// The report of `eval` for the input `text` (named `input` in errors): every result finite,
/// or an error that names the input, the state and the value.
fn evaluate(model: &ambf_model::Model, text: &str, input: &str) -> Result<Value, String> {
    let doc: Value =
        serde_json::from_str(text).map_err(|e| format!("{input}: not valid JSON: {e}"))?;
    let states = doc
        .get("states")
        .and_then(Value::as_array)
        .ok_or_else(|| format!("{input}: expected an object with a \"states\" array"))?;
    let mut data = Data::new(model);
    let e = |e: DynamicsError| e.to_string();
    let n = model.nv;
    let mut results = Vec::with_capacity(states.len());
    for (si, s) in states.iter().enumerate() {
        let fields = s.as_object().ok_or_else(|| {
            format!("{input}: states[{si}] must be an object with keys q, qd, qdd, tau, got {s}")
        })?;
        if let Some(k) = fields.keys().find(|k| !STATE_KEYS.contains(&k.as_str())) {
            return Err(format!(
                "{input}: states[{si}] has the unknown key \"{k}\" (the keys are q, qd, qdd, tau)"
            ));
        }
        let get = |key: &str| -> Result<Vec<f64>, String> {
            let mut v = vec![0.0; n];
            if let Some(x) = fields.get(key) {
                from_value(model, x, &format!("states[{si}].{key}"), &mut v)
                    .map_err(|e| format!("{input}: {e}"))?;
            }
            Ok(v)
        };
        let (q, qd, qdd, tau_in) = (get("q")?, get("qd")?, get("qdd")?, get("tau")?);
        forward_kinematics(model, &mut data, &q).map_err(e)?;
        let links: Vec<Value> = (1..=n).map(|i| mat4(&data.o_m_i[i])).collect();
        let mut bodies = Map::new();
        for b in &model.bodies {
            bodies.insert(
                b.name.clone(),
                mat4(&(data.o_m_i[b.link] * b.body_placement)),
            );
        }
        let mut jac = |rf| -> Result<Vec<Value>, String> {
            (1..=n)
                .map(|i| {
                    frame_jacobian_from_kinematics(model, &mut data, i, &Se3::identity(), rf)
                        .map(rows6)
                        .map_err(e)
                })
                .collect()
        };
        let (j_local, j_world, j_lwa) = (
            jac(ReferenceFrame::Local)?,
            jac(ReferenceFrame::World)?,
            jac(ReferenceFrame::LocalWorldAligned)?,
        );
        let tau: Vec<f64> = rnea(model, &mut data, &q, &qd, &qdd)
            .map_err(e)?
            .iter()
            .copied()
            .collect();
        let g: Vec<f64> = gravity(model, &mut data, &q)
            .map_err(e)?
            .iter()
            .copied()
            .collect();
        let nle: Vec<f64> = nonlinear_effects(model, &mut data, &q, &qd)
            .map_err(e)?
            .iter()
            .copied()
            .collect();
        let m = crba(model, &mut data, &q).map_err(e)?;
        let m_rows: Vec<Vec<f64>> = (0..n).map(|r| m.row(r).iter().copied().collect()).collect();
        let qdd_aba: Vec<f64> = aba(model, &mut data, &q, &qd, &tau_in)
            .map_err(e)?
            .iter()
            .copied()
            .collect();
        let names: Vec<&str> = model.joint_names().collect();
        let inputs = [
            ("q", &q[..]),
            ("qd", &qd[..]),
            ("qdd", &qdd[..]),
            ("tau", &tau_in[..]),
        ];
        for (what, v) in [
            ("tau", &tau[..]),
            ("g", &g[..]),
            ("nle", &nle[..]),
            ("qdd_aba", &qdd_aba[..]),
        ] {
            ensure_finite(model, &format!("states[{si}].{what}"), v, &names, &inputs)
                .map_err(|e| format!("{input}: {e}"))?;
        }
        let m_flat: Vec<f64> = m_rows.iter().flatten().copied().collect();
        ensure_finite(model, &format!("states[{si}].M"), &m_flat, &[], &inputs)
            .map_err(|e| format!("{input}: {e}"))?;
        let y = joint_torque_regressor(model, &mut data, &q, &qd, &qdd).map_err(e)?;
        let y_rows: Vec<Vec<f64>> = (0..n).map(|r| y.row(r).iter().copied().collect()).collect();
        let y_flat: Vec<f64> = y_rows.iter().flatten().copied().collect();
        ensure_finite(
            model,
            &format!("states[{si}].regressor"),
            &y_flat,
            &[],
            &inputs,
        )
        .map_err(|e| format!("{input}: {e}"))?;
        results.push(json!({
            "link_placements": links, "body_placements": bodies,
            "jacobians_local": j_local, "jacobians_world": j_world, "jacobians_local_world_aligned": j_lwa,
            "tau": tau, "g": g, "M": m_rows, "nle": nle, "qdd_aba": qdd_aba,
            "regressor": y_rows,
        }));
    }
    Ok(json!({
        "joints": model.joint_names().collect::<Vec<_>>(),
        "links": model.link_names[1..].to_vec(),
        "bodies": model.bodies.iter().map(|b| b.name.clone()).collect::<Vec<_>>(),
        "gravity": model.gravity.as_slice(),
        "results": results,
    }))
}

#[cfg(test)]
mod tests {
    //! The eval input fuzzed: mutated JSON documents (numbers replaced by extreme, out-of-range
    //! and non-JSON ones, or by values of every other type; lines deleted, duplicated, cut)
    //! never panic, and what `eval` returns holds only finite numbers (serde writes a
    //! non-finite f64 as null) or is an error that names the input. `AMBF_FUZZ_CASES=N` sets a
    //! long run.
    use super::*;
    use ambf_test_support::mutate::{apply_all, fuzz_cases, json_values, mutation, HOSTILE_JSON};
    use proptest::prelude::*;

    fn models() -> &'static [ambf_model::Model] {
        static M: std::sync::OnceLock<Vec<ambf_model::Model>> = std::sync::OnceLock::new();
        M.get_or_init(|| {
            ["kuka", "psm"]
                .iter()
                .map(|n| ambf_test_support::models::shipped(n))
                .collect()
        })
    }

    /// A valid input: a state by joint name and one by arrays, every key used.
    fn seed(m: &ambf_model::Model) -> String {
        let names: Vec<&str> = m.joint_names().collect();
        let by_name: Vec<String> = names
            .iter()
            .enumerate()
            .map(|(k, n)| format!("\"{n}\": {}", 0.1 * k as f64 - 0.2))
            .collect();
        let array = |x: f64| {
            let v: Vec<String> = (0..m.nv)
                .map(|k| format!("{}", x + 0.01 * k as f64))
                .collect();
            format!("[{}]", v.join(", "))
        };
        format!(
            "{{\"states\": [\n  {{\"q\": {{{}}},\n   \"qd\": {},\n   \"qdd\": {},\n   \"tau\": {}}},\n  {{\"q\": {},\n   \"tau\": {{{}}}}}\n]}}",
            by_name.join(", "),
            array(0.5),
            array(-1.0),
            array(2.0),
            array(0.3),
            by_name.join(", ")
        )
    }

    /// Every number in `v` is finite and there is no null.
    fn finite(v: &Value) -> bool {
        match v {
            Value::Null => false,
            Value::Number(x) => x.as_f64().is_some_and(f64::is_finite),
            Value::Array(a) => a.iter().all(finite),
            Value::Object(o) => o.values().all(finite),
            _ => true,
        }
    }

    #[test]
    fn the_seed_evaluates() {
        for m in models() {
            let r = evaluate(m, &seed(m), "seed.json").unwrap();
            assert!(finite(&r));
            assert_eq!(r["results"].as_array().unwrap().len(), 2);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: fuzz_cases(64), failure_persistence: None, ..ProptestConfig::default() })]
        #[test]
        fn mutated_eval_inputs_give_finite_results_or_named_errors(
            which in 0usize..2,
            muts in prop::collection::vec(mutation(HOSTILE_JSON), 1..4),
        ) {
            let m = &models()[which];
            let text = apply_all(&seed(m), &muts, json_values);
            match evaluate(m, &text, "input.json") {
                Ok(r) => prop_assert!(finite(&r), "a non-finite result from {text}: {r}"),
                Err(e) => prop_assert!(e.starts_with("input.json: "), "{e}"),
            }
        }
    }
}
