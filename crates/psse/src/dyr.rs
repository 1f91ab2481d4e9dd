//! PSS/E dynamic data (DYR) files read into typed model records.
//!
//! A record is `BUS 'MODEL' ID value value … /` and may run over several lines; the `/` ends
//! it. The values of each model are named fields in PSS/E's order (checked against the
//! `psse-dyr.yaml` of ANDES 2.0.0, see the crate README for the one place they differ). A
//! model this reader does not know, a user-written model (`BUS 'USRMDL' ID 'NAME' …`) and a
//! record that is not a PSS/E model at all (ANDES writes `Line 'Toggle' …` events into its DYR
//! files) are errors naming the model, the bus and the line, unless the caller drops that
//! model by name: then they are returned as [`Dropped`].

use crate::PsseError;
use crate::record::{Record, Token, split};

/// Defines a model record: a struct of named `f64` fields in PSS/E order, with the PSS/E name
/// of each field for messages.
macro_rules! model {
    ($(#[$doc:meta])* $name:ident, [$($field:ident = $label:literal),* $(,)?]) => {
        $(#[$doc])*
        #[derive(Debug, Clone, PartialEq)]
        #[allow(missing_docs)]
        pub struct $name { $(pub $field: f64,)* }

        impl $name {
            /// PSS/E names of the fields, in file order.
            pub const FIELDS: &'static [&'static str] = &[$($label),*];

            fn from_values(v: &[f64]) -> Self {
                let mut it = v.iter().copied();
                Self { $($field: it.next().unwrap_or(f64::NAN),)* }
            }

            /// `(PSS/E field name, value)` in file order.
            pub fn values(&self) -> Vec<(&'static str, f64)> {
                vec![$(($label, self.$field)),*]
            }
        }
    };
}

model!(
    /// Classical machine: constant EMF behind the source reactance `ZX` of the RAW record.
    Gencls, [h_s = "H", d_pu = "D"]
);
model!(
    /// Round-rotor machine (two q-axis rotor circuits); PSS/E takes X''q = X''d.
    Genrou, [
        t_do_p_s = "T'do", t_do_pp_s = "T''do", t_qo_p_s = "T'qo", t_qo_pp_s = "T''qo",
        h_s = "H", d_pu = "D", xd_pu = "Xd", xq_pu = "Xq", xd_p_pu = "X'd", xq_p_pu = "X'q",
        xd_pp_pu = "X''d", xl_pu = "Xl", s_1_0_pu = "S(1.0)", s_1_2_pu = "S(1.2)",
    ]
);
model!(
    /// Salient-pole machine (one q-axis rotor circuit); also the data of GENSAE.
    Gensal, [
        t_do_p_s = "T'do", t_do_pp_s = "T''do", t_qo_pp_s = "T''qo", h_s = "H", d_pu = "D",
        xd_pu = "Xd", xq_pu = "Xq", xd_p_pu = "X'd", xd_pp_pu = "X''d", xl_pu = "Xl",
        s_1_0_pu = "S(1.0)", s_1_2_pu = "S(1.2)",
    ]
);
model!(
    /// IEEE 421.5 AC1A alternator-rectifier exciter.
    Esac1a, [
        tr_s = "TR", tb_s = "TB", tc_s = "TC", ka_pu = "KA", ta_s = "TA", va_max_pu = "VAMAX",
        va_min_pu = "VAMIN", te_s = "TE", kf_pu = "KF", tf_s = "TF", kc_pu = "KC", kd_pu = "KD",
        ke_pu = "KE", e1_pu = "E1", se_e1_pu = "SE(E1)", e2_pu = "E2", se_e2_pu = "SE(E2)",
        vr_max_pu = "VRMAX", vr_min_pu = "VRMIN",
    ]
);
model!(
    /// Bus- or solid-fed static exciter.
    Scrx, [
        ta_over_tb = "TA/TB", tb_s = "TB", k_pu = "K", te_s = "TE", e_min_pu = "EMIN",
        e_max_pu = "EMAX", cswitch = "CSWITCH", rc_over_rfd = "rc/rfd",
    ]
);
model!(
    /// Simplified excitation system.
    Sexs, [
        ta_over_tb = "TA/TB", tb_s = "TB", k_pu = "K", te_s = "TE", e_min_pu = "EMIN",
        e_max_pu = "EMAX",
    ]
);
model!(
    /// IEEE type DC2 exciter (EXDC2) and IEEE type 1 (IEEEX1): the same fields.
    Exdc2, [
        tr_s = "TR", ka_pu = "KA", ta_s = "TA", tb_s = "TB", tc_s = "TC", vr_max_pu = "VRMAX",
        vr_min_pu = "VRMIN", ke_pu = "KE", te_s = "TE", kf_pu = "KF", tf1_s = "TF1",
        switch = "SWITCH", e1_pu = "E1", se_e1_pu = "SE(E1)", e2_pu = "E2", se_e2_pu = "SE(E2)",
    ]
);
model!(
    /// IEEE type ST1 static exciter.
    Exst1, [
        tr_s = "TR", vi_max_pu = "VIMAX", vi_min_pu = "VIMIN", tc_s = "TC", tb_s = "TB",
        ka_pu = "KA", ta_s = "TA", vr_max_pu = "VRMAX", vr_min_pu = "VRMIN", kc_pu = "KC",
        kf_pu = "KF", tf_s = "TF",
    ]
);
model!(
    /// IEEE 421.5 ST3A static exciter.
    Esst3a, [
        tr_s = "TR", vi_max_pu = "VIMAX", vi_min_pu = "VIMIN", km_pu = "KM", tc_s = "TC",
        tb_s = "TB", ka_pu = "KA", ta_s = "TA", vr_max_pu = "VRMAX", vr_min_pu = "VRMIN",
        kg_pu = "KG", kp_pu = "KP", ki_pu = "KI", vb_max_pu = "VBMAX", kc_pu = "KC",
        xl_pu = "XL", vg_max_pu = "VGMAX", theta_p_deg = "THETAP", tm_s = "TM",
        vm_max_pu = "VMMAX", vm_min_pu = "VMMIN",
    ]
);
model!(
    /// Steam turbine-governor.
    Tgov1, [
        r_pu = "R", t1_s = "T1", v_max_pu = "VMAX", v_min_pu = "VMIN", t2_s = "T2",
        t3_s = "T3", dt_pu = "Dt",
    ]
);
model!(
    /// IEEE type 1 speed-governing model (two ICONs, then 20 CONs).
    Ieeeg1, [
        jbus = "JBUS", m = "M", k_pu = "K", t1_s = "T1", t2_s = "T2", t3_s = "T3",
        uo_pu_s = "Uo", uc_pu_s = "Uc", p_max_pu = "PMAX", p_min_pu = "PMIN", t4_s = "T4",
        k1 = "K1", k2 = "K2", t5_s = "T5", k3 = "K3", k4 = "K4", t6_s = "T6", k5 = "K5",
        k6 = "K6", t7_s = "T7", k7 = "K7", k8 = "K8",
    ]
);
model!(
    /// Hydro turbine-governor.
    Hygov, [
        r_pu = "R", r_temp_pu = "r", tr_s = "Tr", tf_s = "Tf", tg_s = "Tg", velm_pu_s = "VELM",
        g_max_pu = "GMAX", g_min_pu = "GMIN", tw_s = "TW", at_pu = "At", dturb_pu = "Dturb",
        q_nl_pu = "qNL",
    ]
);
model!(
    /// IEEE stabiliser (two ICONs, then 16 CONs).
    Ieeest, [
        mode = "IC1", bus_remote = "IC2", a1 = "A1", a2 = "A2", a3 = "A3", a4 = "A4", a5 = "A5",
        a6 = "A6", t1_s = "T1", t2_s = "T2", t3_s = "T3", t4_s = "T4", t5_s = "T5", t6_s = "T6",
        ks_pu = "KS", ls_max_pu = "LSMAX", ls_min_pu = "LSMIN", vcu_pu = "VCU", vcl_pu = "VCL",
    ]
);
model!(
    /// Dual-input stabiliser (four ICONs, then 16 CONs).
    St2cut, [
        mode1 = "ICON1", bus1 = "ICON2", mode2 = "ICON3", bus2 = "ICON4", k1_pu = "K1",
        k2_pu = "K2", t1_s = "T1", t2_s = "T2", t3_s = "T3", t4_s = "T4", t5_s = "T5",
        t6_s = "T6", t7_s = "T7", t8_s = "T8", t9_s = "T9", t10_s = "T10", ls_max_pu = "LSMAX",
        ls_min_pu = "LSMIN", vcu_pu = "VCU", vcl_pu = "VCL",
    ]
);

/// A dynamic model of one machine and its data.
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)]
pub enum Model {
    Gencls(Gencls),
    Genrou(Genrou),
    Gensal(Gensal),
    Gensae(Gensal),
    Esac1a(Esac1a),
    Scrx(Scrx),
    Sexs(Sexs),
    Exdc2(Exdc2),
    Ieeex1(Exdc2),
    Exst1(Exst1),
    Esst3a(Esst3a),
    Tgov1(Tgov1),
    Ieeeg1(Ieeeg1),
    Hygov(Hygov),
    Ieeest(Ieeest),
    St2cut(St2cut),
}

/// The PSS/E names this reader knows, each with its field names.
pub const MODELS: &[(&str, &[&str])] = &[
    ("GENCLS", Gencls::FIELDS),
    ("GENROU", Genrou::FIELDS),
    ("GENSAL", Gensal::FIELDS),
    ("GENSAE", Gensal::FIELDS),
    ("ESAC1A", Esac1a::FIELDS),
    ("SCRX", Scrx::FIELDS),
    ("SEXS", Sexs::FIELDS),
    ("EXDC2", Exdc2::FIELDS),
    ("IEEEX1", Exdc2::FIELDS),
    ("EXST1", Exst1::FIELDS),
    ("ESST3A", Esst3a::FIELDS),
    ("TGOV1", Tgov1::FIELDS),
    ("IEEEG1", Ieeeg1::FIELDS),
    ("HYGOV", Hygov::FIELDS),
    ("IEEEST", Ieeest::FIELDS),
    ("ST2CUT", St2cut::FIELDS),
];

impl Model {
    fn build(name: &str, v: &[f64]) -> Option<Self> {
        Some(match name {
            "GENCLS" => Self::Gencls(Gencls::from_values(v)),
            "GENROU" => Self::Genrou(Genrou::from_values(v)),
            "GENSAL" => Self::Gensal(Gensal::from_values(v)),
            "GENSAE" => Self::Gensae(Gensal::from_values(v)),
            "ESAC1A" => Self::Esac1a(Esac1a::from_values(v)),
            "SCRX" => Self::Scrx(Scrx::from_values(v)),
            "SEXS" => Self::Sexs(Sexs::from_values(v)),
            "EXDC2" => Self::Exdc2(Exdc2::from_values(v)),
            "IEEEX1" => Self::Ieeex1(Exdc2::from_values(v)),
            "EXST1" => Self::Exst1(Exst1::from_values(v)),
            "ESST3A" => Self::Esst3a(Esst3a::from_values(v)),
            "TGOV1" => Self::Tgov1(Tgov1::from_values(v)),
            "IEEEG1" => Self::Ieeeg1(Ieeeg1::from_values(v)),
            "HYGOV" => Self::Hygov(Hygov::from_values(v)),
            "IEEEST" => Self::Ieeest(Ieeest::from_values(v)),
            "ST2CUT" => Self::St2cut(St2cut::from_values(v)),
            _ => return None,
        })
    }

    /// The PSS/E model name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Gencls(_) => "GENCLS",
            Self::Genrou(_) => "GENROU",
            Self::Gensal(_) => "GENSAL",
            Self::Gensae(_) => "GENSAE",
            Self::Esac1a(_) => "ESAC1A",
            Self::Scrx(_) => "SCRX",
            Self::Sexs(_) => "SEXS",
            Self::Exdc2(_) => "EXDC2",
            Self::Ieeex1(_) => "IEEEX1",
            Self::Exst1(_) => "EXST1",
            Self::Esst3a(_) => "ESST3A",
            Self::Tgov1(_) => "TGOV1",
            Self::Ieeeg1(_) => "IEEEG1",
            Self::Hygov(_) => "HYGOV",
            Self::Ieeest(_) => "IEEEST",
            Self::St2cut(_) => "ST2CUT",
        }
    }

    /// What the model is to its machine.
    pub fn role(&self) -> Role {
        match self {
            Self::Gencls(_) | Self::Genrou(_) | Self::Gensal(_) | Self::Gensae(_) => Role::Machine,
            Self::Esac1a(_)
            | Self::Scrx(_)
            | Self::Sexs(_)
            | Self::Exdc2(_)
            | Self::Ieeex1(_)
            | Self::Exst1(_)
            | Self::Esst3a(_) => Role::Exciter,
            Self::Tgov1(_) | Self::Ieeeg1(_) | Self::Hygov(_) => Role::Governor,
            Self::Ieeest(_) | Self::St2cut(_) => Role::Stabiliser,
        }
    }
}

/// What a model is to the machine it belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Role {
    Machine,
    Exciter,
    Governor,
    Stabiliser,
}

/// One model record of a DYR file.
#[derive(Debug, Clone, PartialEq)]
pub struct DyrRecord {
    /// 1-based line where the record starts.
    pub line: usize,
    /// The machine's bus.
    pub bus: u32,
    /// The machine's id (as in its RAW generator record).
    pub id: String,
    /// The model and its data.
    pub model: Model,
}

/// A record the caller chose to drop, kept so the import can list it.
#[derive(Debug, Clone, PartialEq)]
pub struct Dropped {
    /// 1-based line where the record starts.
    pub line: usize,
    /// The bus field as written (not always a number in non-PSS/E records).
    pub bus: String,
    /// The model name (for `USRMDL`, `USRMDL` itself).
    pub model: String,
}

/// A DYR file's records.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dyr {
    /// The file name it was read from.
    pub file: String,
    /// Records of known models, in file order.
    pub records: Vec<DyrRecord>,
    /// Records dropped on request, in file order.
    pub dropped: Vec<Dropped>,
}

/// Reads a DYR file's text; `file` names it in messages. A record whose model is in `drop`
/// (PSS/E names, upper case) is set aside in [`Dyr::dropped`] whatever its data.
pub fn parse(text: &str, file: &str, drop: &[String]) -> Result<Dyr, PsseError> {
    let mut dyr = Dyr {
        file: file.to_owned(),
        ..Dyr::default()
    };
    let mut fields: Vec<Token> = Vec::new();
    let mut start = 0;
    for (k, line) in text.lines().enumerate() {
        let n = k + 1;
        if line.trim_start().starts_with("@!") || line.trim_start().starts_with("//") {
            continue;
        }
        let (mut tokens, ended) = split(line).map_err(|why| PsseError::at(file, n, why))?;
        if fields.is_empty() {
            start = n;
        }
        fields.append(&mut tokens);
        if ended {
            if !fields.is_empty() {
                one_record(&mut dyr, file, start, std::mem::take(&mut fields), drop)?;
            }
            fields.clear();
        }
    }
    if !fields.is_empty() {
        return Err(PsseError::at(
            file,
            start,
            "the record has no closing '/' before the end of the file",
        ));
    }
    Ok(dyr)
}

fn one_record(
    dyr: &mut Dyr,
    file: &str,
    line: usize,
    fields: Vec<Token>,
    drop: &[String],
) -> Result<(), PsseError> {
    let r = Record {
        file,
        line,
        kind: "DYR",
        fields,
    };
    let bus_text = r.text(0, "");
    let model = r.text(1, "").to_ascii_uppercase();
    if model.is_empty() {
        return Err(r.err("field 2 (model name) is missing"));
    }
    if drop.iter().any(|d| d.eq_ignore_ascii_case(&model)) {
        dyr.dropped.push(Dropped {
            line,
            bus: bus_text,
            model,
        });
        return Ok(());
    }
    let bus = crate::record::parse_real(&bus_text)
        .filter(|b| b.fract() == 0.0 && *b >= 1.0 && *b <= f64::from(u32::MAX))
        .map(|b| b as u32);
    let Some(bus) = bus else {
        return Err(r.err(format!(
            "'{model}' at '{bus_text}' is not a PSS/E model record (its first field is not a \
             bus number); drop it with --drop {model}"
        )));
    };
    let Some(&(_, names)) = MODELS.iter().find(|(m, _)| *m == model) else {
        let what = if model == "USRMDL" {
            format!("user-written model '{}' (USRMDL)", r.text(3, "?"))
        } else {
            format!("model '{model}'")
        };
        return Err(r.err(format!(
            "{what} at bus {bus} is not supported; drop it with --drop {model}"
        )));
    };
    let id = r.text(2, "1");
    let values = &r.fields[3.min(r.fields.len())..];
    if values.len() != names.len() {
        let missing = names.get(values.len()).map_or(String::new(), |n| {
            format!("; field {} ({n}) is the first missing", values.len() + 1)
        });
        return Err(r.err(format!(
            "{model} at bus {bus} id '{id}' has {} values, expected {} ({}){missing}",
            values.len(),
            names.len(),
            names.join(", ")
        )));
    }
    let mut v = Vec::with_capacity(values.len());
    for (k, name) in names.iter().enumerate() {
        v.push(r.real(3 + k, &format!("{model} {name}"), None)?);
    }
    let model = Model::build(&model, &v).ok_or_else(|| r.err(format!("model '{model}'")))?;
    dyr.records.push(DyrRecord {
        line,
        bus,
        id,
        model,
    });
    Ok(())
}
