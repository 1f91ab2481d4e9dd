//! What PSS/E does not describe at all: the plant, the PMU, the level, fault places, breakers,
//! clearing schemes and the default run. Each is the import's documented choice.

use super::doc::{Doc, num, string, strings};
use super::{Ctx, Unit, bus_name};
use crate::PsseError;

/// The plant and PMU the import settled on, with the reasons for the header.
pub(super) struct Choices {
    pub(super) plant: Vec<String>,
    pub(super) plant_why: String,
    pub(super) pmu_bus: String,
    pub(super) pmu_why: String,
    /// `(branch, at_bus)` of every branch at the PMU bus.
    pub(super) currents: Vec<(String, String)>,
}

/// The lines and transformers that the import writes, `(name, bus, bus)`.
fn branches(ctx: &Ctx<'_>) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    for t in ctx.raw.transformers.iter().filter(|t| t.stat == 1) {
        out.push((
            format!("T{}-{}-{}", t.from, t.to, t.ckt),
            bus_name(t.from),
            bus_name(t.to),
        ));
    }
    for b in ctx.raw.branches.iter().filter(|b| b.in_service) {
        out.push((
            format!("L{}-{}-{}", b.from, b.to, b.ckt),
            bus_name(b.from),
            bus_name(b.to),
        ));
    }
    out
}

pub(super) fn choose(
    ctx: &Ctx<'_>,
    units: &[Unit<'_>],
    o: &super::Options,
) -> Result<Choices, PsseError> {
    let file = &ctx.raw.file;
    let err = |m: String| PsseError::File {
        file: file.clone(),
        message: m,
    };
    let (plant, plant_why) = if o.plant.is_empty() {
        let first = units
            .first()
            .ok_or_else(|| err("no generator in service: a case needs a plant".to_owned()))?;
        (
            vec![first.name.clone()],
            "DEFAULT: the first in-service generator; --plant chooses".to_owned(),
        )
    } else {
        for p in &o.plant {
            if !units.iter().any(|u| &u.name == p) {
                let valid: Vec<&str> = units.iter().map(|u| u.name.as_str()).collect();
                return Err(err(format!(
                    "--plant {p}: no such machine; machines: {}",
                    valid.join(", ")
                )));
            }
        }
        (o.plant.clone(), "--plant".to_owned())
    };
    let all = branches(ctx);
    let (pmu_bus, pmu_why) = match &o.pmu_bus {
        Some(b) => {
            if !ctx.raw.buses.iter().any(|x| bus_name(x.number) == *b) {
                return Err(err(format!("--pmu-bus {b}: no such bus")));
            }
            (b.clone(), "--pmu-bus".to_owned())
        }
        None => {
            let unit = units.iter().find(|u| u.name == plant[0]);
            let own = unit.map_or(String::new(), |u| bus_name(u.generator.bus));
            let kv = |n: &str| {
                ctx.raw
                    .buses
                    .iter()
                    .find(|b| bus_name(b.number) == n)
                    .map_or(0.0, |b| b.base_kv)
            };
            let stepup = ctx
                .raw
                .transformers
                .iter()
                .filter(|t| t.stat == 1)
                .find_map(|t| {
                    let (i, j) = (bus_name(t.from), bus_name(t.to));
                    if i == own && kv(&j) > kv(&i) {
                        Some(j)
                    } else if j == own && kv(&i) > kv(&j) {
                        Some(i)
                    } else {
                        None
                    }
                });
            match stepup {
                Some(hv) => (
                    hv,
                    format!(
                        "DEFAULT: the HV side of {}'s step-up transformer; --pmu-bus chooses",
                        plant[0]
                    ),
                ),
                None => (
                    own,
                    format!(
                        "DEFAULT: {}'s own bus (it has no step-up transformer); --pmu-bus chooses",
                        plant[0]
                    ),
                ),
            }
        }
    };
    let currents = all
        .iter()
        .filter(|(_, a, b)| *a == pmu_bus || *b == pmu_bus)
        .map(|(n, _, _)| (n.clone(), pmu_bus.clone()))
        .collect();
    Ok(Choices {
        plant,
        plant_why,
        pmu_bus,
        pmu_why,
        currents,
    })
}

pub(super) fn write(ctx: &Ctx<'_>, doc: &mut Doc, units: &[Unit<'_>], c: &Choices) {
    doc.table("[plant]");
    doc.kv(
        "machines",
        &strings(c.plant.iter().map(String::as_str)),
        &c.plant_why,
    );
    doc.table("[pmu]");
    doc.kv_str("voltage_bus", &c.pmu_bus, &c.pmu_why);
    let cur: Vec<String> = c
        .currents
        .iter()
        .map(|(b, at)| format!("{{ branch = {}, at_bus = {} }}", string(b), string(at)))
        .collect();
    doc.kv(
        "currents",
        &format!("[{}]", cur.join(", ")),
        "DEFAULT: every branch at the PMU bus",
    );
    doc.table("[[level]]");
    doc.kv_str("name", "base", "DEFAULT: the one level, the RAW dispatch");
    let p: Vec<String> = units
        .iter()
        .filter(|u| !u.slack)
        .map(|u| format!("{} = {}", string(&u.name), num(u.generator.pg_mw)))
        .collect();
    doc.kv(
        "p_mw",
        &format!("{{ {} }}", p.join(", ")),
        "RAW generator PG of every machine at a PV bus",
    );
    doc.table("[[topology]]");
    doc.kv_str("name", "base", "the RAW network as it is");
    doc.table("[fault]");
    doc.kv("kinds", "[\"3ph\", \"1ph\"]", "");
    doc.kv_num(
        "r_on_ohm",
        0.01,
        "DEFAULT: PSS/E has no fault data; PSCAD's fault ON resistance, as in kundur-omib",
    );
    doc.kv_num("t_on_s", 0.1, "DEFAULT: fault inception");
    let lines: Vec<String> = ctx
        .raw
        .branches
        .iter()
        .filter(|b| b.in_service)
        .map(|b| format!("L{}-{}-{}", b.from, b.to, b.ckt))
        .collect();
    doc.out
        .push_str("\n# DEFAULT: fault places at every bus and at both ends of every line.\n");
    for b in &ctx.raw.buses {
        doc.table("[[place]]");
        doc.kv_str("name", &format!("bus-{}", b.number), "");
        doc.kv_str("bus", &bus_name(b.number), "");
    }
    for l in &lines {
        for end in ["from", "to"] {
            doc.table("[[place]]");
            doc.kv_str("name", &format!("{l}-{end}"), "");
            doc.kv_str("line", l, "");
            doc.kv_str("end", end, "");
        }
    }
    doc.out
        .push_str("\n# DEFAULT: a breaker at both ends of every line.\n");
    for l in &lines {
        for end in ["from", "to"] {
            doc.table("[[breaker]]");
            doc.kv_str("name", &format!("CB-{l}-{end}"), "");
            doc.kv_str("line", l, "");
            doc.kv_str("end", end, "");
        }
    }
    for (name, action) in [
        ("self", "self_clear"),
        ("trip", "trip"),
        ("reclose", "trip_reclose"),
    ] {
        doc.table("[[clearing]]");
        doc.kv_str("name", name, "");
        doc.kv_str("action", action, "");
        if name == "reclose" {
            doc.kv_num(
                "dead_time_s",
                0.5,
                "DEFAULT: a typical high-speed reclosing dead time",
            );
        }
    }
    doc.table("[scenario]");
    doc.comment("DEFAULT: a three-phase fault at the PMU bus, self-clearing after 0.1 s.");
    doc.kv_str("level", "base", "");
    doc.kv_str("topology", "base", "");
    doc.kv_str("place", &format!("bus-{}", c.pmu_bus), "");
    doc.kv_str("fault", "3ph", "");
    doc.kv_str("clearing", "self", "");
    doc.kv_num("duration_s", 0.1, "");
    doc.kv_num("t_end_s", 2.0, "");
    doc.kv("step_s", "50e-6", "");
}
