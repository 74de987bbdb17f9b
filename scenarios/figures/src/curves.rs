//! A study's points as curves: the points that share every swept value but
//! the one on the horizontal axis, ordered along it.

use discflow_scenarios::{Study, Summary};

/// One curve of a figure.
pub(crate) struct Curve {
    /// The swept values that make it, `"α = 0.333"` (empty with one curve).
    pub label: String,
    /// Its points: horizontal value, index into the summary's points.
    pub points: Vec<(f64, usize)>,
}

/// Points grouped into curves (every swept value but `x` equal), each
/// sorted by `x`; `None` when a point has no number at `x`. Without a sweep
/// the one point is one curve at `x = 0`.
pub(crate) fn curves(study: &Study, summary: &Summary) -> Option<Vec<Curve>> {
    let Some((x, _)) = study.x_axis() else {
        return Some(vec![Curve {
            label: String::new(),
            points: (0..summary.points.len()).map(|i| (i as f64, i)).collect(),
        }]);
    };
    let curve_axis = study.curve_axis();
    let mut out: Vec<(Vec<String>, Curve)> = Vec::new();
    for (i, p) in summary.points.iter().enumerate() {
        let xv = p.params.get(&x).and_then(|v| v.as_f64())?;
        let key: Vec<String> = study
            .sweep
            .iter()
            .filter(|(path, _)| *path != x)
            .map(|(path, _)| {
                let label = match &curve_axis {
                    Some((c, l)) if c == path => l.clone(),
                    _ => path.clone(),
                };
                format!(
                    "{label} = {}",
                    discflow_scenarios::outputs::cell_json(p.params.get(path))
                )
            })
            .collect();
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, c)) => c.points.push((xv, i)),
            None => out.push((
                key.clone(),
                Curve {
                    label: key.join(", "),
                    points: vec![(xv, i)],
                },
            )),
        }
    }
    for (_, c) in &mut out {
        c.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    Some(out.into_iter().map(|(_, c)| c).collect())
}
