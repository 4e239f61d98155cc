//! Study B: friction stir welding of two Al 2017-T451 plates with the DEM thermo-mechanical law
//! of the first seed (docs/theory.md §8): particles with linear repulsion, adhesion from the three
//! surfaces A/B/C in (T, U), damping whose power is heat, seed conduction (`2λh` per pair in 2D);
//! the two walls that bound the field are fixed and at ambient temperature (heat leaves only
//! there); a rigid rotating disc tool stirs. Writes the cohesion map in three classes (raw /
//! weaker / harder), the temperature field, and the material by plate of origin before and after.
//!
//! ```text
//! cargo run --release --example fsw2d_dem                 # --quick (default), ~1 min
//! cargo run --release --example fsw2d_dem -- --paper      # d = 0.1 mm, mass scaling 10
//! ```
mod common;

use mca::prelude::*;
use mca::thermal::{CohesionClass, DemLaw, DemMaterial, DemSystem, DemTool};
use std::fmt::Write as _;

type R<T> = std::result::Result<T, String>;

fn main() {
    if let Err(e) = go() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn go() -> R<()> {
    // Study B's tool parameters are not published: ω = 1500 rad/s and V = 0.2 m/s keep the
    // temperatures inside the adhesion tables (at 1600π rad/s the tool heats the first layer past
    // twice the melting point within a millisecond).
    let (mut d, mut scaling, mut travel, mut v, mut omega) = (4e-4, 100.0, 3e-3, 0.2, 1500.0);
    let mut out = "out/fsw2d_dem".to_string();
    let (mut resume, mut every): (bool, Option<u64>) = (false, None);
    let mut it = std::env::args().skip(1);
    let num = |k: &str, v: Option<String>| -> R<f64> {
        let v = v.ok_or(format!("{k} needs a value"))?;
        let x: f64 = v.parse().map_err(|e| format!("{k} {v}: {e}"))?;
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(format!("{k} must be finite and > 0, got {v}"))
        }
    };
    while let Some(k) = it.next() {
        match k.as_str() {
            "--quick" => {}
            "--paper" => {
                d = 1e-4;
                scaling = 10.0;
                travel = 10e-3;
            }
            "--spacing" => d = num(&k, it.next())?,
            "--mass-scaling" => scaling = num(&k, it.next())?,
            "--travel" => travel = num(&k, it.next())?,
            "--v-trans" => v = num(&k, it.next())?,
            "--omega" => omega = num(&k, it.next())?,
            "--out" => out = it.next().ok_or("--out needs a value")?,
            "--resume" => {
                out = it.next().ok_or("--resume needs a folder")?;
                resume = true;
            }
            "--checkpoint-every" => every = Some(num(&k, it.next())?.max(1.0) as u64),
            "--help" | "-h" => {
                println!("fsw2d_dem: study B with the DEM thermo-mechanical law\n  --quick (default) d = 0.4 mm, mass scaling 100, 3 mm travel\n  --paper  d = 0.1 mm, mass scaling 10, 10 mm travel\n  --spacing D --mass-scaling S --travel L --v-trans V (m/s, 0.2) --omega W (rad/s, 1500) --out DIR\n  --checkpoint-every N (steps; default every 300 s and at the end) --resume DIR (continue the run whose output folder is DIR)");
                return Ok(());
            }
            other => return Err(format!("unknown option {other}; try --help")),
        }
    }
    let dir = common::output_dir(&out)?;
    let (length, width, r_pin, x_pin) = (25e-3, 10e-3, 1.5e-3, 8e-3);
    if x_pin + r_pin + travel > length - 2.0 * d {
        return Err(format!(
            "a travel of {travel} m takes the tool out of the plates"
        ));
    }
    let t_amb = 293.15;
    // Particles: a hexagonal packing of touching discs, a hole for the tool.
    let row = 0.5 * 3f64.sqrt() * d;
    let lattice = Lattice::new(Packing::Hexagonal, d)
        .map_err(|e| e.to_string())?
        .with_origin([0.0, 0.5 * row, 0.0]);
    let sites: Vec<[f64; 3]> = lattice
        .sites_in_box([0.0, -0.5 * width, 0.0], [length, 0.5 * width, 0.0])
        .into_iter()
        .filter(|p| ((p[0] - x_pin).powi(2) + p[1] * p[1]).sqrt() >= r_pin + 0.5 * d)
        .collect();
    let x: Vec<_> = sites.iter().map(|&p| D2::vec(p)).collect();
    let plate: Vec<u8> = sites.iter().map(|p| (p[1] > 0.0) as u8).collect();
    let n = x.len();
    // Law: K = E h (E = 72.4 GPa, h = d), cold raw adhesion γ₀ = σ_y d h (σ_y = 275 MPa),
    // U₀ = 1 mm, T_melt = 786 K (2017 solidus); unpublished, stated in docs/fsw.md.
    let h = d;
    let k = 72.4e9 * h;
    let law =
        DemLaw::illustrative(k, 275e6 * d * h, 1e-3, t_amb, 786.0).map_err(|e| e.to_string())?;
    let mat = DemMaterial {
        mass_scaling: scaling,
        ..DemMaterial::al2017()
    };
    let mut sys =
        DemSystem::<D2>::new(law, x, vec![0.5 * d; n], plate.clone(), mat, h, t_amb, 0.25)
            .map_err(|e| e.to_string())?;
    let walls: Vec<usize> = (0..n)
        .filter(|&i| sites[i][1].abs() > 0.5 * width - row)
        .collect();
    sys.hold(&walls, t_amb).map_err(|e| e.to_string())?;
    let mut tool = DemTool {
        centre: [x_pin, 0.0, 0.0],
        radius: r_pin,
        omega,
        velocity: [0.0; 3],
        temperature: t_amb,
        conductance_factor: 0.0,
    };
    sys.set_tool(tool).map_err(|e| e.to_string())?;
    let t_rot = 0.5e-3;
    let t_end = t_rot + travel / v;
    let total = (t_end / sys.dt()).ceil() as u64;
    println!(
        "fsw2d_dem: {n} particles (d = {d:.3e} m, mass scaling ×{scaling}), dt = {:.3e} s, {total} steps; \
         ω = {omega:.1} rad/s, V_trans = {v} m/s after {t_rot:.1e} s of rotation; walls at {t_amb} K",
        sys.dt()
    );
    let before: Vec<(f64, f64)> = sites.iter().map(|p| (p[0], p[1])).collect();
    // VTK frames for ParaView: the state at 10 times, atomically written, with a .pvd index.
    let vtk_dir = dir.join("vtk");
    std::fs::create_dir_all(&vtk_dir).map_err(|e| format!("{}: {e}", vtk_dir.display()))?;
    let mut frames: Vec<(f64, String)> = Vec::new();
    let write_frame = |sys: &DemSystem<D2>, frames: &mut Vec<(f64, String)>| -> R<()> {
        let name = format!("dem_{:05}.vtu", frames.len());
        mca::core::output::vtk::write_atomic(&vtk_dir.join(&name), sys.vtu().as_bytes())
            .map_err(|e| e.to_string())?;
        frames.push((sys.time(), name));
        let mut pvd = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n<Collection>\n",
        );
        for (t, f) in frames.iter() {
            let _ = writeln!(pvd, "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{f}\"/>");
        }
        pvd.push_str("</Collection>\n</VTKFile>\n");
        mca::core::output::vtk::write_atomic(&vtk_dir.join("dem.pvd"), pvd.as_bytes())
            .map_err(|e| e.to_string())
    };
    // Checkpoints: the system, the frames written and whether the tool travels yet, with the
    // options that fix the physics (a resume must give the same).
    use mca::core::checkpoint::{CheckpointDir, Codec, Schedule};
    let kind = "fsw2d_dem-run";
    let key = format!("d {d:e} s {scaling:e} travel {travel:e} v {v:e} omega {omega:e}");
    let ck_dir = dir.join("checkpoints");
    let mut moving = false;
    let mut start = 0u64;
    let resumed = if resume {
        common::resume(&ck_dir, kind, &key, |r| {
            let frames: Vec<(f64, String)> = Codec::get(r)?;
            let moving: bool = Codec::get(r)?;
            Ok((frames, moving, DemSystem::<D2>::decode(r)?))
        })?
    } else {
        None
    };
    if let Some(((f, m, s), _)) = resumed {
        (frames, moving, sys) = (f, m, s);
        tool = *sys.tool().expect("tool");
        start = sys.steps();
    } else {
        write_frame(&sys, &mut frames)?;
    }
    let mut ck = CheckpointDir::new(
        &ck_dir,
        2,
        Schedule {
            every_steps: every,
            every_seconds: Some(300.0),
        },
    )
    .map_err(|e| e.to_string())?;
    let frame_every = (total / 10).max(1);
    let pb = common::progress(total, "DEM weld");
    let t0 = std::time::Instant::now();
    for step in start..total {
        if !moving && sys.time() >= t_rot {
            tool.centre = sys.tool().expect("tool").centre;
            tool.velocity = [v, 0.0, 0.0];
            sys.set_tool(tool).map_err(|e| e.to_string())?;
            moving = true;
        }
        sys.step().map_err(|e| e.to_string())?;
        if (step + 1) % frame_every == 0 {
            write_frame(&sys, &mut frames)?;
        }
        if ck.due(step + 1) || step + 1 == total {
            let mut w = common::payload(&key);
            frames.put(&mut w);
            moving.put(&mut w);
            sys.encode(&mut w);
            ck.write(step + 1, &w.finish(kind))
                .map_err(|e| e.to_string())?;
        }
        if step % 500 == 0 {
            pb.set_position(step);
            if std::env::var("DEM_DEBUG").is_ok() {
                let t = sys.temperatures();
                let tmax = t.iter().cloned().fold(0.0, f64::max);
                let (stored, made, _) = sys.heat_balance();
                eprintln!("step {step} t = {:.3e} s: T max {tmax:.1} K, KE {:.3e} J, heat made {made:.3e} J {:?}, stored {stored:.3e}", sys.time(), sys.kinetic_energy(), sys.heat_sources());
            }
        }
    }
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let tool_now = *sys.tool().expect("tool");
    let xy: Vec<(f64, f64)> = sys.positions().iter().map(|p| (p[0], p[1])).collect();
    let window = (0.0, length, -0.5 * width, 0.5 * width);
    let decor = |legend: Vec<(String, (u8, u8, u8))>,
                 bar: Option<(f64, f64, &'static str)>,
                 c: [f64; 3]| common::MapDecor {
        circles: vec![(c[0], c[1], r_pin)],
        legend,
        colorbar: bar,
        labels: None,
    };
    let pc = |p: &[u8]| -> Vec<(u8, u8, u8)> {
        p.iter()
            .map(|&p| {
                if p == 0 {
                    (40, 90, 200)
                } else {
                    (235, 140, 30)
                }
            })
            .collect()
    };
    let plates_legend = || {
        vec![
            ("plate y < 0".to_string(), (40, 90, 200)),
            ("plate y > 0".to_string(), (235, 140, 30)),
        ]
    };
    common::disc_map(
        &dir.join("plates_before.png"),
        "DEM: material by plate of origin, before",
        &before,
        &pc(&plate),
        0.6 * d,
        window,
        &decor(plates_legend(), None, [x_pin, 0.0, 0.0]),
    )?;
    common::disc_map(
        &dir.join("plates_after.png"),
        "DEM: material by plate of origin, after (white: pores)",
        &xy,
        &pc(sys.plates()),
        0.6 * d,
        window,
        &decor(plates_legend(), None, tool_now.centre),
    )?;
    let classes = sys.cohesion_map();
    let class_color = |c: &CohesionClass| match c {
        CohesionClass::Raw => (170, 170, 170),
        CohesionClass::Weaker => (60, 120, 220),
        CohesionClass::Harder => (220, 50, 40),
    };
    let cc: Vec<_> = classes.iter().map(class_color).collect();
    common::disc_map(
        &dir.join("cohesion_map.png"),
        "DEM cohesion map: raw / weaker / harder than raw material",
        &xy,
        &cc,
        0.6 * d,
        window,
        &decor(
            vec![
                ("raw".into(), (170, 170, 170)),
                ("weaker".into(), (60, 120, 220)),
                ("harder (nugget)".into(), (220, 50, 40)),
            ],
            None,
            tool_now.centre,
        ),
    )?;
    let temps = sys.temperatures();
    let (tlo, thi) = temps
        .iter()
        .fold((f64::MAX, f64::MIN), |a, &t| (a.0.min(t), a.1.max(t)));
    let thi = thi.max(tlo + 1.0);
    let tc: Vec<_> = temps
        .iter()
        .map(|&t| common::colormap((t - tlo) / (thi - tlo)))
        .collect();
    common::disc_map(
        &dir.join("temperature.png"),
        "DEM temperature (K); walls y = ±5 mm at ambient",
        &xy,
        &tc,
        0.6 * d,
        window,
        &decor(vec![], Some((tlo, thi, "T (K)")), tool_now.centre),
    )?;
    // Tables.
    let (a, b, c) = sys.surface_counts();
    let count = |k: CohesionClass| classes.iter().filter(|&&c| c == k).count();
    let (stored, made, out_heat) = sys.heat_balance();
    let mut txt = String::new();
    let _ = writeln!(txt, "fsw2d_dem: {n} particles, d = {d:.3e} m, mass scaling ×{scaling}, {total} steps in {wall:.1} s, {} contact searches", sys.searches());
    let _ = writeln!(
        txt,
        "pairs on each adhesion surface: A (welded) {a}, B (between plates) {b}, C (raw) {c}"
    );
    let _ = writeln!(
        txt,
        "cohesion map: raw {}, weaker {}, harder {}",
        count(CohesionClass::Raw),
        count(CohesionClass::Weaker),
        count(CohesionClass::Harder)
    );
    let _ = writeln!(
        txt,
        "temperature: max {:.1} K, mean {:.2} K",
        thi,
        temps.iter().sum::<f64>() / n as f64
    );
    let _ = writeln!(txt, "heat: made {made:.4e} J, left through the walls {out_heat:.4e} J, stored {stored:.4e} J (balance {:.1e} J)", stored - (made - out_heat));
    print!("{txt}");
    std::fs::write(dir.join("summary.txt"), &txt).map_err(|e| e.to_string())?;
    let mut csv = String::from("x_m,y_m,plate,temperature_K,cohesion,integral_displacement_m\n");
    for i in 0..n {
        let _ = writeln!(
            csv,
            "{:.6e},{:.6e},{},{:.3},{:?},{:.4e}",
            xy[i].0,
            xy[i].1,
            sys.plates()[i],
            temps[i],
            classes[i],
            sys.displacements()[i]
        );
    }
    std::fs::write(dir.join("particles.csv"), csv).map_err(|e| e.to_string())?;
    println!("wrote {}: plates_before.png plates_after.png cohesion_map.png temperature.png summary.txt particles.csv vtk/dem.pvd", dir.display());
    Ok(())
}
