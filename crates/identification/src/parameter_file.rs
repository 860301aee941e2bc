//! The identified parameters as a file: per link its mass, COM and inertia about the COM (the
//! full estimate θ̂, link frames of the model), per driven joint its terms, and the base
//! parameters with their standard deviations and the combination each stands for. YAML, so
//! that a reader can see what was identified and from what.
//!
//! A link is physically consistent when its mass is positive and its inertia about the COM
//! is positive semidefinite with the triangle inequalities (`I_xx + I_yy ≥ I_zz`, …) on its
//! principal moments: what a rigid body can have (the pseudo-inertia is then PSD;
//! Wensing et al. 2017). Least squares does not enforce it.
use crate::{Identification, IdentifyOptions, Method};
use ambf_algorithms::{inertia_from_parameters, LINK_PARAMETERS};
use ambf_spatial::{principal_moments, PrincipalMoments};
use std::fmt::Write as _;

/// The links of θ whose parameters no rigid body can have, with the reason.
pub fn inconsistent_links(ident: &Identification) -> Vec<(String, String)> {
    let model = ident.model.model();
    let mut out = Vec::new();
    for link in 1..=model.nv {
        let p: [f64; LINK_PARAMETERS] = ident.theta
            [(link - 1) * LINK_PARAMETERS..link * LINK_PARAMETERS]
            .try_into()
            .unwrap_or([0.0; LINK_PARAMETERS]);
        let name = model.link_names[link].clone();
        if p[0].is_nan() || p[0] <= 0.0 {
            out.push((name, format!("mass {:.6e} kg is not positive", p[0])));
            continue;
        }
        let ic = inertia_from_parameters(&p).inertia_at_com();
        match principal_moments(&ic, 1e-12) {
            PrincipalMoments::Negative(d) => out.push((
                name,
                format!(
                    "the inertia about the COM has a negative principal moment ({:.6e} kg·m²)",
                    d.min()
                ),
            )),
            PrincipalMoments::BreaksTriangle(d) => out.push((
                name,
                format!(
                    "the principal moments {:.6e}, {:.6e}, {:.6e} kg·m² break the triangle inequality",
                    d.x, d.y, d.z
                ),
            )),
            PrincipalMoments::Physical(_) => {}
        }
    }
    out
}

/// The parameter file (see the module documentation).
pub fn parameter_file(ident: &Identification, opts: &IdentifyOptions, logs: &[String]) -> String {
    let model = ident.model.model();
    let e = &ident.estimate;
    let mut s = String::new();
    let method = match opts.method {
        Method::Ordinary => "ols",
        Method::Weighted => "wls",
        Method::Consistent => "consistent",
    };
    let _ = writeln!(
        s,
        "# Identified by ambf-force identify ({method}) from {} samples of:",
        ident.samples
    );
    for l in logs {
        let _ = writeln!(s, "#   {l}");
    }
    let _ = writeln!(
        s,
        "# {} base parameters, condition number {:.4e}, residual RMS {:.6e}.",
        ident.base.len(),
        e.condition,
        e.residual_rms
    );
    let _ = writeln!(s, "model: {:?}", model.source.display().to_string());
    let _ = writeln!(
        s,
        "loops: {}",
        if opts.closed && !model.loops.is_empty() {
            "closed"
        } else {
            "cut"
        }
    );
    let _ = writeln!(
        s,
        "# The full estimate nearest the file's values (what the motion does not determine keeps\n# them); link frames of the model; inertia about the COM in link axes."
    );
    let _ = writeln!(s, "links:");
    for link in 1..=model.nv {
        let p: [f64; LINK_PARAMETERS] = ident.theta
            [(link - 1) * LINK_PARAMETERS..link * LINK_PARAMETERS]
            .try_into()
            .unwrap_or([0.0; LINK_PARAMETERS]);
        let inertia = inertia_from_parameters(&p);
        let (c, ic) = if p[0] != 0.0 {
            (inertia.com(), inertia.inertia_at_com())
        } else {
            (Default::default(), inertia.rot)
        };
        let _ = writeln!(s, "  {:?}:", model.link_names[link]);
        let _ = writeln!(s, "    mass: {:e}", p[0]);
        let _ = writeln!(s, "    com: [{:e}, {:e}, {:e}]", c.x, c.y, c.z);
        let _ = writeln!(
            s,
            "    inertia: {{ixx: {:e}, iyy: {:e}, izz: {:e}, ixy: {:e}, ixz: {:e}, iyz: {:e}}}",
            ic[(0, 0)],
            ic[(1, 1)],
            ic[(2, 2)],
            ic[(0, 1)],
            ic[(0, 2)],
            ic[(1, 2)]
        );
    }
    let names = ident.model.terms().names();
    if !names.is_empty() {
        let _ = writeln!(s, "joints:");
        let rigid = LINK_PARAMETERS * model.nv;
        for (row, &k) in ident.model.driven().iter().enumerate() {
            let _ = write!(s, "  {:?}: {{", model.joints[k + 1].name);
            for (t, n) in names.iter().enumerate() {
                let long = match *n {
                    "fv" => "viscous",
                    "fc" => "coulomb",
                    "tau0" => "offset",
                    _ => "spring",
                };
                let v = ident.theta[rigid + row * names.len() + t];
                let _ = write!(s, "{}{long}: {v:e}", if t > 0 { ", " } else { "" });
            }
            let _ = writeln!(s, "}}");
        }
    }
    let _ = writeln!(s, "base_parameters:");
    for i in 0..ident.base.len() {
        let describe = ident
            .base
            .describe_with(i, |p| ident.model.parameter_name(p));
        let _ = writeln!(
            s,
            "  - {{value: {:e}, std: {:e}, combination: {:?}}}",
            e.beta[i], e.std[i], describe
        );
    }
    s
}
