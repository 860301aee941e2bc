//! Identified link parameters written back into the robot's own ADF file, as AMBF reads
//! them: per body `mass`, `inertial offset.position` (the COM in the body frame) and
//! `inertia {ix, iy, iz}`. AMBF takes the inertia diagonal in the inertial frame, and that
//! frame's orientation also fixes its hinges' zero angles (Bullet's frames A and B live in
//! the bodies' COM frames), so the file's inertial-offset orientation is kept and the
//! identified inertia is written as its diagonal in that frame; products of inertia in it
//! are dropped and reported. Moving the inertial offset's position moves only the COM.
//! Everything else in the file is kept line for line.
//!
//! Only a link that carries one body can be written (a link merged from several bodies by
//! fixed joints has one inertia for all of them), and only one a rigid body can be; the
//! others are listed and left as they were.
use ambf_algorithms::{inertia_from_parameters, LINK_PARAMETERS};
use ambf_model::Model;
use ambf_spatial::{matrix_to_rpy, principal_moments, Mat3, PrincipalMoments};

/// The rewritten file and what it could not say.
#[derive(Clone, Debug)]
pub struct AdfOutput {
    /// The ADF text.
    pub text: String,
    /// Links left as they were (link name, reason).
    pub unchanged: Vec<(String, String)>,
    /// Links written with their products of inertia dropped (link name, the largest, kg·m²).
    pub products_dropped: Vec<(String, f64)>,
}

/// `adf_text` (the model's own file) with the links of θ written into their bodies (see the
/// module documentation).
pub fn adf_with_parameters(
    model: &Model,
    theta: &[f64],
    adf_text: &str,
) -> Result<AdfOutput, String> {
    let mut lines: Vec<String> = adf_text.lines().map(str::to_string).collect();
    let mut unchanged = Vec::new();
    let mut products_dropped = Vec::new();
    for link in 1..=model.nv {
        let bodies: Vec<_> = model.bodies.iter().filter(|b| b.link == link).collect();
        let name = &model.link_names[link];
        if bodies.len() != 1 {
            unchanged.push((
                name.clone(),
                format!("{} bodies share its inertia (fixed joints)", bodies.len()),
            ));
            continue;
        }
        let body = bodies[0];
        let p: [f64; LINK_PARAMETERS] = theta
            .get((link - 1) * LINK_PARAMETERS..link * LINK_PARAMETERS)
            .and_then(|s| s.try_into().ok())
            .ok_or("θ is shorter than the model's links")?;
        if p[0].is_nan() || p[0] <= 0.0 {
            unchanged.push((name.clone(), format!("mass {} is not positive", p[0])));
            continue;
        }
        let inertia = inertia_from_parameters(&p);
        // COM and inertia about it, from link to body (mesh) axes.
        let x = &body.body_placement;
        let com = x.inv_act_point(&inertia.com());
        let ic: Mat3 = x.rot.transpose() * inertia.inertia_at_com() * x.rot;
        // In the file's inertial frame (orientation kept: it sets the joints' zeros).
        let r0 = body.body_placement.rot.transpose() * body.com_placement.rot;
        let inf = r0.transpose() * ic * r0;
        let (a, b, c) = (inf[(0, 0)], inf[(1, 1)], inf[(2, 2)]);
        let moments = nalgebra::Vector3::new(a, b, c);
        let products = inf[(0, 1)]
            .abs()
            .max(inf[(0, 2)].abs())
            .max(inf[(1, 2)].abs());
        let dropped = products > 1e-9 * moments.amax();
        if !matches!(
            principal_moments(&Mat3::from_diagonal(&moments), 1e-12),
            PrincipalMoments::Physical(_)
        ) {
            unchanged.push((
                name.clone(),
                format!("moments {a:.6e}, {b:.6e}, {c:.6e} kg·m² are not a rigid body's"),
            ));
            continue;
        }
        if dropped {
            products_dropped.push((name.clone(), products));
        }
        let rpy = matrix_to_rpy(&r0);
        let new = [
            format!("mass: {:e}", p[0]),
            format!(
                "inertia: {{ix: {:e}, iy: {:e}, iz: {:e}}}",
                a.max(0.0),
                b.max(0.0),
                c.max(0.0)
            ),
            format!(
                "inertial offset: {{position: {{x: {:e}, y: {:e}, z: {:e}}}, orientation: {{r: {:e}, p: {:e}, y: {:e}}}}}",
                com.x, com.y, com.z, rpy.x, rpy.y, rpy.z
            ),
        ];
        replace_keys(&mut lines, &body.id, &new)
            .map_err(|e| format!("{}: {e}", model.source.display()))?;
    }
    let mut text = lines.join("\n");
    text.push('\n');
    Ok(AdfOutput {
        text,
        unchanged,
        products_dropped,
    })
}

/// In the top-level block `id:`, removes the keys `mass`, `inertia` and `inertial offset`
/// (with their nested lines) and inserts `new` at the block's indentation.
fn replace_keys(lines: &mut Vec<String>, id: &str, new: &[String]) -> Result<(), String> {
    let header = format!("{id}:");
    let start = lines
        .iter()
        .position(|l| l.trim_end() == header)
        .ok_or_else(|| format!("no top-level block `{header}`"))?;
    let end = (start + 1..lines.len())
        .find(|&i| {
            let l = &lines[i];
            !l.trim().is_empty() && !l.starts_with(' ') && !l.starts_with('#')
        })
        .unwrap_or(lines.len());
    let indent = lines[start + 1..end]
        .iter()
        .find(|l| !l.trim().is_empty())
        .map(|l| l.len() - l.trim_start().len())
        .unwrap_or(2);
    let pad = " ".repeat(indent);
    let mut kept = Vec::new();
    let mut dropping = false;
    for l in &lines[start + 1..end] {
        let depth = l.len() - l.trim_start().len();
        if !l.trim().is_empty() && depth <= indent {
            let key = l.trim_start().split(':').next().unwrap_or("");
            dropping = matches!(key, "mass" | "inertia" | "inertial offset");
        }
        if !dropping {
            kept.push(l.clone());
        }
    }
    let mut block: Vec<String> = new.iter().map(|n| format!("{pad}{n}")).collect();
    block.extend(kept);
    lines.splice(start + 1..end, block);
    Ok(())
}
