//! The seam between the network solver and the devices that have their own dynamics
//! (synchronous machines, and anything else integrated outside the nodal equations).
//!
//! The network sees such a device as a three-phase Norton equivalent at its terminal nodes:
//!
//! ```text
//! i_into_network_a = injection_a − conductance_s · v_terminal_v
//! ```
//!
//! `conductance_s` is constant for as long as the device exists, so the network stamps it once
//! and never refactorizes because of a device. `injection_a` is predicted by the device from its
//! own state before each solve (the one-step interface delay); after the solve the device is
//! told the terminal voltages it produced and advances its state.
//!
//! All quantities here are SI (volts, amperes, siemens), instantaneous values, phases in order
//! a, b, c; see `docs/conventions.md`.

/// A three-phase device coupled to the network through a constant-conductance Norton
/// equivalent and a predicted current injection.
pub trait NortonDevice: std::fmt::Debug + Send {
    /// Constant 3×3 conductance matrix between the terminal nodes and ground, in siemens.
    fn conductance_s(&self) -> [[f64; 3]; 3];

    /// The current source, in amperes flowing into the network at each terminal node, to use
    /// in the solve for time `t_next_s`. Called exactly once per step, before the solve.
    fn injection_a(&mut self, t_next_s: f64) -> [f64; 3];

    /// The terminal voltages, in volts, that the solve for `t_next_s` produced. Called exactly
    /// once per step, after the solve; the device advances its state to `t_next_s`.
    fn accept_voltage(&mut self, v_terminal_v: [f64; 3], t_next_s: f64);

    /// `injection_a` of every device of a simulation, in order, into `out` (one entry per
    /// device). A device type can override it to take several devices' independent work side
    /// by side; each device must get the bits `injection_a` would give it. Default: one after
    /// another.
    fn injections_a(devices: &mut [Self], t_next_s: f64, out: &mut [[f64; 3]])
    where
        Self: Sized,
    {
        for (d, o) in devices.iter_mut().zip(out) {
            *o = d.injection_a(t_next_s);
        }
    }

    /// `accept_voltage` of every device of a simulation, in order, `v_terminal_v[k]` for
    /// `devices[k]`. A device type can override it as [`Self::injections_a`]. Default: one
    /// after another.
    fn accept_voltages(devices: &mut [Self], v_terminal_v: &[[f64; 3]], t_next_s: f64)
    where
        Self: Sized,
    {
        for (d, &v) in devices.iter_mut().zip(v_terminal_v) {
            d.accept_voltage(v, t_next_s);
        }
    }

    /// Called right before `injection_a` of a step that the network takes as two
    /// backward-Euler half steps (critical damping adjustment, Marti & Lin 1989: the step
    /// after every switching), with the same constant conductance as every other step. A
    /// device with inductive memory should integrate that step the same way, or the
    /// trapezoidal rule's undamped step-to-step oscillation after the discontinuity survives
    /// inside it. Default: ignored (the device stays trapezoidal).
    fn damp_next_step(&mut self) {}

    /// On a damped step only, after the first half-step solve: the terminal voltages, in
    /// volts, at the mid step `t_mid_s`; returns the injection for the second half step, or
    /// `None` to keep the one `injection_a` gave (the default). `accept_voltage` follows at
    /// the end of the step as usual.
    fn mid_step_injection_a(&mut self, _v_mid_v: [f64; 3], _t_mid_s: f64) -> Option<[f64; 3]> {
        None
    }
}
