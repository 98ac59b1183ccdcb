"""A trained partitioner as a device controller: ONNX and dependency-free C99.

:func:`extract` reads a loaded :class:`~hapticgym.agents.wrappers.AgentPolicy` (an SB3 model
and its wrappers) into an :class:`ExportSpec` (plain numbers: observation scales, history
length, action repeat, the actor's layers, the partition parameterization). From it
:func:`write_onnx` builds ``policy.onnx`` and :func:`write_c` writes ``policy.h`` /
``policy.c``; both compute, per control tick, exactly what ``AgentPolicy.predict`` does:

1. ``o = clip(obs / scale, -10, 10)`` (``wrappers.scale_obs``; fixed device scales),
2. on a decision tick (every ``action_repeat`` ticks, the first tick of an episode included):
   push ``o`` into the history of the last ``history`` scaled observations (oldest first; at
   the first tick every slot is ``o``) and run the actor on it: the deterministic action,
   clipped to [-1, 1] (PPO) or squashed by tanh (SAC/TQC/TD3); hold it until the next decision,
3. every tick: the partition (``wrappers.action``) of the held action with this tick's raw
   observation: brake fraction ``f = (a0 + 1)/2`` of ``|tau_d|`` to the brake, the motor the
   rest (plus ``a1 * residual_scale * max motor torque``, or ``tau_d`` minus the measured brake
   torque), mapped to the env action in [-1, 1]^2 (``hapticgym.envs.spaces``); or, for a
   ``baseline_residual`` model on ``loadcell_deltaF``, that baseline on this tick's raw
   observation (offset calibration, delta-F detector, release latch, brake branch; float64 as
   in Python) changed by the held action (``wrappers.residual_on_baseline``).

The state carried between ticks: the history, the held action, the tick phase (0 ...
``action_repeat`` - 1) and a started flag (and the baseline's state, ``BASELINE_STATE``). ONNX takes and returns it as explicit tensors; the
C code keeps it in ``hapticgym_state``. torch, SB3, onnx and onnxruntime are imported inside
the functions that need them.
"""

from __future__ import annotations

import ctypes
import json
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from hapticgym.envs.errors import ConfigError

from .wrappers import CLIP, AgentPolicy, BaselineResidual, Partition

TOL = 1e-5  # max abs difference of the env action, export vs the SB3 policy
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu", "silu")

UNITS = {"theta": "rad", "omega": "rad/s", "tau_d": "N·m", "brake_torque": "N·m",
         "user_torque": "N·m", "brake_current": "A", "motor_current": "A", "last_brake": "-",
         "last_motor": "-"}
MEANING = {
    "theta": "encoder angle (quantized)",
    "omega": "velocity estimate (filtered backward difference)",
    "tau_d": "desired torque of the virtual object at the measured angle",
    "brake_torque": "brake torque on the rotor (drum load cell / torque sensor)",
    "user_torque": "handle torque transducer",
    "brake_current": "brake coil current",
    "motor_current": "motor armature current",
    "last_brake": "the brake command sent on the previous tick (-1, brake off, at the first)",
    "last_motor": "the motor command sent on the previous tick (0 at the first)",
}
# Observation fields that are the controller's own previous output: the exported function keeps
# them in its state (value at the first tick of an episode, index in the action).
FED_BACK = {"last_brake": (-1.0, 0), "last_motor": (0.0, 1)}


@dataclass
class ExportSpec:
    """Everything the exported controller computes, as plain numbers."""

    name: str
    algo: str
    preset: str
    control_rate: float
    fields: tuple[str, ...]
    scale: np.ndarray | None           # per-field divisor (None: no scaling)
    history: int
    action_repeat: int
    layers: list = field(default_factory=list)  # ("dense", W[out, in], b[out]) / ("act", name, param)
    squash: str = "clip"               # "clip" (PPO) or "tanh" (SAC/TQC: tanh after the mean)
    agent_dim: int = 2
    partition: dict | None = None      # None: the agent's action is the env action
    brake_rated_torque: float = 0.0
    motor_max_output_torque: float = 0.0
    fed_back: tuple[str, ...] = ()     # trailing fields kept in the state (the last action)
    baseline: dict | None = None       # baseline_residual on loadcell_deltaF (:func:`_baseline_of`)

    @property
    def n_obs(self) -> int:
        """Fields the network sees (per history frame)."""
        return len(self.fields)

    @property
    def n_fed(self) -> int:
        """Fields the controller feeds (the measured ones)."""
        return self.n_obs - len(self.fed_back)

    @property
    def inputs(self) -> tuple[str, ...]:
        return self.fields[:self.n_fed]

    @property
    def n_in(self) -> int:
        return self.n_obs * self.history


# ------------------------------------------------------------------------------- extraction
def _layers_of(module) -> list:
    """Flatten a torch Sequential/Linear/activation chain into ("dense"|"act", ...) entries."""
    from torch import nn

    out = []
    mods = list(module) if isinstance(module, nn.Sequential) else [module]
    for m in mods:
        if isinstance(m, nn.Sequential):
            out += _layers_of(m)
        elif isinstance(m, nn.Linear):
            w = m.weight.detach().cpu().numpy().astype(np.float32)
            b = (m.bias.detach().cpu().numpy().astype(np.float32) if m.bias is not None
                 else np.zeros(w.shape[0], np.float32))
            out.append(("dense", w, b))
        elif isinstance(m, nn.Tanh):
            out.append(("act", "tanh", 0.0))
        elif isinstance(m, nn.ReLU):
            out.append(("act", "relu", 0.0))
        elif isinstance(m, nn.ELU):
            out.append(("act", "elu", float(m.alpha)))
        elif isinstance(m, nn.LeakyReLU):
            out.append(("act", "leaky_relu", float(m.negative_slope)))
        elif isinstance(m, nn.GELU):
            if m.approximate != "none":
                raise ConfigError("export: GELU with tanh approximation is not supported")
            out.append(("act", "gelu", 0.0))
        elif isinstance(m, nn.SiLU):
            out.append(("act", "silu", 0.0))
        elif isinstance(m, (nn.Identity, nn.Flatten)):
            continue
        else:
            raise ConfigError(f"export: layer {type(m).__name__} is not supported")
    return out


def _actor(model) -> tuple[list, str]:
    """(layers, squash) of the deterministic actor of an SB3 model."""
    from stable_baselines3.common.torch_layers import FlattenExtractor

    name = type(model).__name__
    pol = model.policy
    if "Recurrent" in name:
        raise ConfigError(f"export: {name}: recurrent policies are not exportable (LSTM state)")
    if name == "PPO" or name == "A2C":
        if not isinstance(pol.pi_features_extractor, FlattenExtractor):
            raise ConfigError("export: only the flat MLP policy is exportable")
        if getattr(pol, "squash_output", False):
            raise ConfigError("export: squashed gSDE PPO policies are not supported")
        return _layers_of(pol.mlp_extractor.policy_net) + _layers_of(pol.action_net), "clip"
    if name in ("SAC", "TQC"):
        actor = pol.actor
        if getattr(actor, "use_sde", False):
            raise ConfigError(f"export: {name} with gSDE is not supported")
        return _layers_of(actor.latent_pi) + _layers_of(actor.mu), "tanh"
    if name in ("TD3", "DDPG"):
        layers = _layers_of(pol.actor.mu)  # ends with its own Tanh
        return layers, "clip"
    raise ConfigError(f"export: algorithm {name} is not supported")


def _baseline_of(res: BaselineResidual, fields: tuple[str, ...]) -> dict:
    """The numbers of a residual on ``loadcell_deltaF`` (its detector, latch, branch logic and
    the residual form); any other baseline is refused."""
    b = res.base
    if b.name != "loadcell_deltaF":
        raise ConfigError(f"export: action mode baseline_residual on baseline {b.name!r} is not "
                          "exportable (only loadcell_deltaF's state machine is folded in)")
    if b.offset_fixed is not None:
        raise ConfigError("export: loadcell_deltaF with a fixed offset is not supported (the "
                          "export folds in the offset calibration)")
    return {"name": b.name, "form": res.form, "residual_scale": float(res.scale),
            "residual_motor_scale": float(res.scale if res.motor_scale is None
                                          else res.motor_scale),
            "residual_brake_max": None if res.brake_max is None else float(res.brake_max),
            "i_tau": fields.index("tau_d"), "i_omega": fields.index("omega"),
            "i_force": fields.index("brake_torque"),
            "dt": float(b.dt), "n0": int(b.detector.n0), "nd": int(b.detector.nd),
            "alpha": float(b.alpha), "beta": float(b.beta), "tau_bm": float(b.tau_bm),
            "latch": bool(b.latch), "reengage_speed": float(b.reengage_speed),
            "rated": float(b.preset.brake.rated_torque),
            "tm": float(b.preset.motor.max_output_torque)}


def extract(agent: AgentPolicy, preset, algo: str, name: str) -> ExportSpec:
    """The export spec of a loaded agent (``load_agent``) on its run's preset."""
    wp = agent.wp
    model = agent.model
    fields = tuple(agent.fields)
    layers, squash = _actor(model)
    n_in = len(fields) * wp.history
    if layers[0][1].shape[1] != n_in:
        raise ConfigError(f"export: the network takes {layers[0][1].shape[1]} inputs, the "
                          f"wrappers give {n_in} ({len(fields)} fields x history {wp.history})")
    agent_dim = layers[-1 if layers[-1][0] == "dense" else -2][1].shape[0]
    part = base = None
    if isinstance(agent.partition, BaselineResidual):
        base = _baseline_of(agent.partition, fields)
    if isinstance(agent.partition, Partition):
        p = agent.partition
        part = {"i_tau": p.i_tau, "i_brake": p.i_brake, "i_gate": p.i_gate, "i_omega": p.i_omega,
                "i_theta": p.i_theta, "outward": p.outward is not None,
                "release_distance": float(p.p.release_distance),
                "residual": p.p.motor != "complement",
                "residual_in_contact_only": p.p.motor == "contact_residual",
                "residual_scale": float(p.p.residual_scale)}
    fed = tuple(f for f in fields if f in FED_BACK)
    if fed and fields[-len(fed):] != fed:
        fed = ()  # not trailing: the controller feeds them itself
    return ExportSpec(
        fed_back=fed, name=name, algo=algo, preset=preset.name, control_rate=float(preset.control_rate),
        fields=fields, scale=None if agent.scale is None else np.asarray(agent.scale, np.float64),
        history=int(wp.history), action_repeat=int(wp.action_repeat), layers=layers,
        squash=squash, agent_dim=int(agent_dim), partition=part, baseline=base,
        brake_rated_torque=float(preset.brake.rated_torque),
        motor_max_output_torque=float(preset.motor.max_output_torque))


# ------------------------------------------------------------------------------------ ONNX
def write_onnx(spec: ExportSpec, path: Path) -> None:
    """``policy.onnx``: inputs obs[n], hist[H*n], held[A], phase[1] (int64), started[1] (int64);
    outputs action[2], hist_out, held_out, phase_out, started_out (feed them back next tick)."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    nodes, inits = [], []
    f32 = TensorProto.FLOAT

    def const(name, value, dtype=np.float32):
        inits.append(numpy_helper.from_array(np.asarray(value, dtype=dtype), name))
        return name

    def node(op, inputs, name, **attrs):
        nodes.append(helper.make_node(op, inputs, [name], name=f"n_{name}", **attrs))
        return name

    n, H, A = spec.n_obs, spec.history, spec.agent_dim
    const("lo", -CLIP)
    const("hi", CLIP)
    const("m1", -1.0)
    const("p1", 1.0)
    const("zero_i", [0], np.int64)
    const("one_i", [1], np.int64)
    const("k_i", [spec.action_repeat], np.int64)
    first = node("Equal", ["started", "zero_i"], "first")
    k_fb = len(spec.fed_back)
    if k_fb:  # the last action, from the state (its first-tick value at the episode start)
        const("last_init", [FED_BACK[f][0] for f in spec.fed_back])
        const("last_idx", [FED_BACK[f][1] for f in spec.fed_back], np.int64)
        last_eff = node("Where", [first, "last_init", "last"], "last_eff")
        full = node("Concat", ["obs", last_eff], "full", axis=0)
    else:
        full = node("Identity", ["obs"], "full")
    if spec.scale is not None:
        const("scale", spec.scale.astype(np.float32))
        o = node("Clip", [node("Div", [full, "scale"], "scaled"), "lo", "hi"], "o")
    else:
        o = node("Identity", [full], "o")
    decide = node("Equal", ["phase", "zero_i"], "decide")
    if H > 1:
        const("s_start", [n], np.int64)
        const("s_end", [n * H], np.int64)
        const("s_axes", [0], np.int64)
        const("reps", [H], np.int64)
        tail = node("Slice", ["hist", "s_start", "s_end", "s_axes"], "tail")
        pushed = node("Concat", [tail, o], "pushed", axis=0)
        filled = node("Tile", [o, "reps"], "filled")
        cand = node("Where", [first, filled, pushed], "cand")
    else:
        cand = node("Identity", [o], "cand")
    x = cand
    for i, layer in enumerate(spec.layers):
        if layer[0] == "dense":
            w = const(f"W{i}", layer[1].T.copy())
            b = const(f"B{i}", layer[2])
            x = node("Add", [node("MatMul", [x, w], f"mm{i}"), b], f"z{i}")
        else:
            kind, par = layer[1], layer[2]
            if kind == "tanh":
                x = node("Tanh", [x], f"act{i}")
            elif kind == "relu":
                x = node("Relu", [x], f"act{i}")
            elif kind == "elu":
                x = node("Elu", [x], f"act{i}", alpha=par)
            elif kind == "leaky_relu":
                x = node("LeakyRelu", [x], f"act{i}", alpha=par)
            elif kind == "silu":
                x = node("Mul", [x, node("Sigmoid", [x], f"sg{i}")], f"act{i}")
            elif kind == "gelu":
                const(f"rs2_{i}", 1.0 / np.sqrt(2.0))
                const(f"half{i}", 0.5)
                e = node("Erf", [node("Mul", [x, f"rs2_{i}"], f"gx{i}")], f"ge{i}")
                x = node("Mul", [node("Mul", [x, f"half{i}"], f"gh{i}"),
                                 node("Add", [e, "p1"], f"g1{i}")], f"act{i}")
    a_new = node("Tanh", [x], "a_new") if spec.squash == "tanh" else \
        node("Clip", [x, "m1", "p1"], "a_new")
    held_out = node("Where", [decide, a_new, "held"], "held_out")
    node("Where", [decide, cand, "hist"], "hist_out")
    node("Mod", [node("Add", ["phase", "one_i"], "phase1"), "k_i"], "phase_out")
    node("Identity", ["one_i"], "started_out")
    extra_in, extra_out = [], []
    if spec.baseline is not None:
        extra_in, extra_out = _onnx_baseline(spec.baseline, const, node, full, held_out, first)
    elif spec.partition is None:
        node("Identity", [held_out], "action")
    else:
        p = spec.partition
        const("half", 0.5)
        const("two", 2.0)
        const("rated", spec.brake_rated_torque)
        const("tm", spec.motor_max_output_torque)
        if p["i_gate"] >= 0 or p["outward"] or p["residual_in_contact_only"]:
            const("zero", 0.0)
        cuts = {"g0": (0, 1), "gt": (p["i_tau"], p["i_tau"] + 1)}
        if p["residual"]:
            cuts["g1"] = (1, 2)
        if p["i_brake"] >= 0:
            cuts["gb"] = (p["i_brake"], p["i_brake"] + 1)
        if p["i_gate"] >= 0:
            cuts["gg"] = (p["i_gate"], p["i_gate"] + 1)
            cuts["gw"] = (p["i_omega"], p["i_omega"] + 1)
        if p["outward"]:
            cuts["gx"] = (p["i_theta"], p["i_theta"] + 1)
        for nm, (s, e) in cuts.items():
            const(f"{nm}_s", [s], np.int64)
            const(f"{nm}_e", [e], np.int64)
        const("ax0", [0], np.int64)
        a0 = node("Slice", [held_out, "g0_s", "g0_e", "ax0"], "a0")
        tau = node("Slice", [full, "gt_s", "gt_e", "ax0"], "tau_d")
        frac = node("Mul", [node("Add", [a0, "p1"], "a0p1"), "half"], "frac")
        brake = node("Mul", [frac, node("Abs", [tau], "abs_tau")], "brake")
        if p["i_gate"] >= 0:  # baselines.base.brake_feasible, sign tests only
            tb = node("Slice", [full, "gg_s", "gg_e", "ax0"], "gate_brake")
            om = node("Slice", [full, "gw_s", "gw_e", "ax0"], "gate_omega")

            def sign_and(x, gx, y, gy, nm):  # (x gx 0) & (y gy 0)
                return node("And", [node(gx, [x, "zero"], f"{nm}_x"),
                                    node(gy, [y, "zero"], f"{nm}_y")], nm)
            same = node("Or", [sign_and(tb, "Greater", tau, "Greater", "g_pp"),
                               sign_and(tb, "Less", tau, "Less", "g_nn")], "g_same")
            against = node("Or", [sign_and(tau, "Greater", om, "Less", "g_pn"),
                                  sign_and(tau, "Less", om, "Greater", "g_np")], "g_against")
            feasible = node("Or", [same, node("And", [node("Equal", [tb, "zero"], "g_tb0"),
                                                      against], "g_rest")], "feasible")
            brake = node("Where", [feasible, brake, "zero"], "brake_gated")
        if p["outward"]:  # wrappers.OutwardGate, in float64 as the Python computes it
            f64 = TensorProto.DOUBLE
            const("zero_d", 0.0, np.float64)
            const("dist_d", p["release_distance"], np.float64)
            th = node("Cast", [node("Slice", [full, "gx_s", "gx_e", "ax0"], "og_th32")], "og_th",
                      to=f64)
            td = node("Cast", [tau], "og_td", to=f64)
            sg = node("Sign", [td], "og_sgn_out")
            x = node("Mul", [node("Neg", [sg], "og_msgn"), th], "og_x")
            new = node("Not", [node("Equal", [sg, "og_sgn"], "og_same")], "og_new")
            p0 = node("Where", [new, x, "og_p"], "og_p0")
            in0 = node("Or", [node("Cast", ["og_in"], "og_in_b", to=TensorProto.BOOL), new],
                       "og_in0")
            deeper = node("Greater", [x, p0], "og_deeper")
            out = node("Less", [x, node("Sub", [p0, "dist_d"], "og_edge")], "og_outside")
            node("Where", [deeper, x, node("Where", [out, node("Add", [x, "dist_d"], "og_xd"),
                                                     p0], "og_p1")], "og_p_out")
            in1 = node("Or", [deeper, node("And", [in0, node("Not", [out], "og_nout")],
                                           "og_kept")], "og_in1")
            node("Cast", [in1], "og_in_out", to=TensorProto.INT64)
            hold = node("Or", [in1, node("Equal", [sg, "zero_d"], "og_free")], "og_hold")
            brake = node("Where", [hold, brake, "zero"], "brake_outward")
            extra_in += [("og_sgn", f64, [1]), ("og_p", f64, [1]), ("og_in", TensorProto.INT64, [1])]
            extra_out += [("og_sgn_out", f64, [1]), ("og_p_out", f64, [1]),
                          ("og_in_out", TensorProto.INT64, [1])]
        if p["i_brake"] >= 0:
            mb = node("Slice", [full, "gb_s", "gb_e", "ax0"], "meas_brake")
            motor = node("Sub", [tau, mb], "motor0")
        else:
            motor = node("Mul", [node("Sub", ["p1", frac], "one_m_f"), tau], "motor0")
        if p["residual"]:
            const("res", p["residual_scale"] * spec.motor_max_output_torque)
            a1 = node("Slice", [held_out, "g1_s", "g1_e", "ax0"], "a1")
            resid = node("Mul", [a1, "res"], "resid")
            if p["residual_in_contact_only"]:  # no residual in free space (tau_d == 0)
                resid = node("Where", [node("Equal", [tau, "zero"], "free_space"), "zero", resid],
                             "resid_contact")
            motor = node("Add", [motor, resid], "motor1")
        ab = node("Clip", [node("Sub", [node("Div", [node("Mul", [brake, "two"], "brake2"), "rated"],
                                             "brake2r"), "p1"], "ab0"), "m1", "p1"], "ab")
        am = node("Clip", [node("Div", [motor, "tm"], "am0"), "m1", "p1"], "am")
        node("Concat", [ab, am], "action", axis=0)
    vi = helper.make_tensor_value_info
    inputs = [vi("obs", f32, [spec.n_fed]), vi("hist", f32, [n * H]), vi("held", f32, [A]),
              vi("phase", TensorProto.INT64, [1]), vi("started", TensorProto.INT64, [1])]
    outputs = [vi("action", f32, [2]), vi("hist_out", f32, [n * H]), vi("held_out", f32, [A]),
               vi("phase_out", TensorProto.INT64, [1]),
               vi("started_out", TensorProto.INT64, [1])]
    inputs += [vi(nm, t, shape) for nm, t, shape in extra_in]
    outputs += [vi(nm, t, shape) for nm, t, shape in extra_out]
    if k_fb:
        node("Gather", ["action", "last_idx"], "last_out", axis=0)
        inputs.append(vi("last", f32, [k_fb]))
        outputs.append(vi("last_out", f32, [k_fb]))
    graph = helper.make_graph(nodes, f"hapticgym_{spec.name}", inputs, outputs, inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)],
                              producer_name="hapticgym")
    model.ir_version = 8  # readable by onnxruntime >= 1.10
    model.doc_string = (f"hapticgym partitioner {spec.name} ({spec.algo}, preset {spec.preset}, "
                        f"{spec.control_rate:g} Hz); obs inputs: {', '.join(spec.inputs)}")
    onnx.checker.check_model(model)
    path.write_bytes(model.SerializeToString())


# The state of the folded loadcell_deltaF baseline: (name, dtype, size or None for [1],
# meaning); ONNX inputs NAME, outputs NAME_out, C fields s->NAME. All zeros at the reset.
BASELINE_STATE = (
    ("df_f", "double", "nd", "the last Nd offset-free forces F (oldest first in ONNX; a ring "
     "at df_fpos in C)"),
    ("df_d", "double", "n0", "the last N0 differences D = F_k - F_(k-Nd) (oldest first in "
     "ONNX; a ring at df_dpos in C)"),
    ("df_k", "double", None, "the running sum k of eq. 6 (dt times the sum of the last N0 D)"),
    ("off_sum", "double", None, "sum of the load-cell readings averaged for the offset"),
    ("off_n", "double", None, "their count (the offset is off_sum / off_n, 0 before any)"),
    ("calibrated", "int64", None, "1 once the offset calibration has ended (the brake was on "
     "or tau_d != 0)"),
    ("released", "int64", None, "the dF release latch"),
    ("brake_on", "int64", None, "1 while in the brake branch (the previous tick's brake "
     "request was > 0)"),
    ("t_on", "double", None, "time since the brake branch was entered [s] (h(t) = "
     "exp(-beta t))"),
)


def _onnx_baseline(bl: dict, const, node, full: str, held_out: str, first: str):
    """The ``loadcell_deltaF`` baseline and the residual on it as ONNX nodes (float64 where
    the Python computes in float64; the shift registers are Slice + Concat). Writes the
    ``action`` output; returns the (name, type, shape) of the extra inputs and outputs."""
    from onnx import TensorProto

    f64, i64 = TensorProto.DOUBLE, TensorProto.INT64

    def d(name, v):
        return const(name, np.atleast_1d(np.asarray(v, np.float64)), np.float64)

    lo, hi = const("ds_m1", -1.0, np.float64), const("ds_p1", 1.0, np.float64)  # Clip bounds

    def cut(src, s, e, name):
        const(f"{name}_s", [s], np.int64)
        const(f"{name}_e", [e], np.int64)
        return node("Slice", [src, f"{name}_s", f"{name}_e", "ax0_i"], name)

    const("ax0_i", [0], np.int64)
    zero, one, two = d("d_zero", 0.0), d("d_one", 1.0), d("d_two", 2.0)
    dt = d("d_dt", bl["dt"])
    x = node("Cast", [full], "x_d", to=f64)
    tau = cut(x, bl["i_tau"], bl["i_tau"] + 1, "bl_tau")
    w = cut(x, bl["i_omega"], bl["i_omega"] + 1, "bl_omega")
    raw = cut(x, bl["i_force"], bl["i_force"] + 1, "bl_raw")
    # offset calibration: the mean reading while tau_d = 0 and the brake is off, until either
    # is not so (then for good)
    calibrating = node("Equal", ["calibrated", "zero_i"], "bl_calibrating")
    off_cond = node("And", [node("Equal", [tau, zero], "bl_tau0"),
                            node("Equal", ["brake_on", "zero_i"], "bl_off")], "bl_off_cond")
    cal = node("And", [calibrating, off_cond], "bl_cal")
    off_sum = node("Where", [cal, node("Add", ["off_sum", raw], "bl_sum1"), "off_sum"],
                   "off_sum_out")
    off_n = node("Where", [cal, node("Add", ["off_n", one], "bl_n1"), "off_n"], "off_n_out")
    ended = node("And", [calibrating, node("Not", [off_cond], "bl_not_off")], "bl_ended")
    node("Where", [ended, "one_i", "calibrated"], "calibrated_out")
    offset = node("Where", [node("Greater", [off_n, zero], "bl_has_n"),
                            node("Div", [off_sum, node("Max", [off_n, one], "bl_n_safe")],
                                 "bl_mean"), zero], "bl_offset")
    F = node("Sub", [raw, offset], "bl_F")
    # the detector (eq. 6-7): F_(k-Nd) and D_(k-N0) leave the shift registers
    nd, n0 = bl["nd"], bl["n0"]
    const("bl_nd", [nd], np.int64)
    fbuf = node("Where", [first, node("Tile", [F, "bl_nd"], "bl_Ffill"), "df_f"], "bl_fbuf")
    f_old = cut(fbuf, 0, 1, "bl_F_old")
    if nd > 1:
        node("Concat", [cut(fbuf, 1, nd, "bl_F_tail"), F], "df_f_out", axis=0)
    else:
        node("Identity", [F], "df_f_out")
    D = node("Sub", [F, f_old], "bl_D")
    d_old = cut("df_d", 0, 1, "bl_D_old")
    if n0 > 1:
        node("Concat", [cut("df_d", 1, n0, "bl_D_tail"), D], "df_d_out", axis=0)
    else:
        node("Identity", [D], "df_d_out")
    k = node("Add", ["df_k", node("Mul", [dt, node("Sub", [D, d_old], "bl_dD")], "bl_dk")],
             "df_k_out")
    dF = node("Mul", [node("Neg", [k], "bl_mk"), node("Sign", [F], "bl_sF")], "bl_dF")
    # the latch
    mag = node("Abs", [tau], "bl_mag")
    sg = node("Sign", [tau], "bl_sg")
    fire = node("GreaterOrEqual", [dF, d("d_alpha", bl["alpha"])], "bl_fire")
    if bl["latch"]:
        inward = node("Mul", [node("Neg", [sg], "bl_msg"), w], "bl_inward")
        clear = node("Or", [node("Equal", [mag, zero], "bl_mag0"),
                            node("Greater", [inward, d("d_reengage", bl["reengage_speed"])],
                                 "bl_moving")], "bl_clear")
        kept = node("Where", [clear, "zero_i", "released"], "bl_kept")
    else:
        kept = node("Identity", ["zero_i"], "bl_kept")
    rel = node("Where", [fire, "one_i", kept], "released_out")
    # branch (eq. 3-5, 8): brake while P >= 0, not released and tau_d != 0
    P = node("Mul", [node("Neg", [tau], "bl_mtau"), w], "bl_P")
    brk = node("And", [node("And", [node("GreaterOrEqual", [P, zero], "bl_P0"),
                                    node("Equal", [rel, "zero_i"], "bl_held")], "bl_b1"),
                       node("Greater", [mag, zero], "bl_mag_pos")], "bl_brk")
    node("Cast", [brk], "brake_on_out", to=i64)
    was_on = node("Equal", ["brake_on", "one_i"], "bl_was_on")
    t_on = node("Where", [brk, node("Where", [was_on, node("Add", ["t_on", dt], "bl_t1"), zero],
                                    "bl_t2"), zero], "t_on_out")
    tau_bs = node("Max", [zero, node("Sub", [mag, d("d_tau_bm", bl["tau_bm"])], "bl_over")],
                  "bl_tau_bs")
    brake_b = node("Sub", [mag, tau_bs], "bl_brake_b")
    if np.isfinite(bl["beta"]):
        h = node("Exp", [node("Mul", [d("d_mbeta", -bl["beta"]), t_on], "bl_bt")], "bl_h")
        motor_b = node("Mul", [node("Add", [tau_bs, node("Mul", [brake_b, h], "bl_bh")],
                                    "bl_m0"), sg], "bl_motor_b")
    else:  # beta = inf: no transient compensation (h = 0)
        motor_b = node("Mul", [node("Add", [tau_bs, zero], "bl_m0"), sg], "bl_motor_b")
    brake = node("Where", [brk, brake_b, zero], "bl_brake")
    motor = node("Where", [brk, motor_b, tau], "bl_motor")
    # the baseline's env action, rounded to float32 as its predict() returns it
    b0 = node("Clip", [node("Sub", [node("Div", [node("Mul", [two, brake], "bl_2b"),
                                                  d("d_rated", bl["rated"])], "bl_2br"), one],
                            "bl_ab0"), lo, hi], "bl_ab")
    b1 = node("Clip", [node("Div", [motor, d("d_tm", bl["tm"])], "bl_am0"), lo, hi],
              "bl_am")
    base = node("Cast", [node("Cast", [node("Concat", [b0, b1], "bl_base_d", axis=0)],
                              "bl_base_f", to=TensorProto.FLOAT)], "bl_base", to=f64)
    # the residual (wrappers.residual_on_baseline), float64 like the Python
    a = node("Clip", [node("Cast", [held_out], "bl_a_d", to=f64), lo, hi], "bl_a")
    a0, a1 = cut(a, 0, 1, "bl_a0"), cut(a, 1, 2, "bl_a1")
    g0, g1 = cut(base, 0, 1, "bl_g0"), cut(base, 1, 2, "bl_g1")
    sc, sm = d("d_rs", bl["residual_scale"]), d("d_rms", bl["residual_motor_scale"])
    if bl["form"] == "relative":
        half, c0 = d("d_half", 0.5), const("ds_0", 0.0, np.float64)
        f0 = node("Add", [one, node("Mul", [sc, a0], "bl_sa0")], "bl_f0")
        if bl.get("residual_brake_max") is not None:  # the largest factor on the brake
            f0 = node("Min", [f0, d("d_bmax", bl["residual_brake_max"])], "bl_f0m")
        u = node("Clip", [node("Mul", [node("Mul", [half, node("Add", [g0, one], "bl_g0p1")],
                                            "bl_u0"), f0], "bl_u1"), c0, hi], "bl_u")
        o0 = node("Sub", [node("Mul", [two, u], "bl_2u"), one], "bl_o0")
        f1 = node("Clip", [node("Add", [one, node("Mul", [sm, a1], "bl_sa1")], "bl_f1p"), c0,
                           one], "bl_f1")  # the motor is only weakened
        o1 = node("Mul", [g1, f1], "bl_o1")
    else:
        o0 = node("Add", [g0, node("Mul", [sc, a0], "bl_sa0")], "bl_o0")
        o1 = node("Add", [g1, node("Mul", [sm, a1], "bl_sa1")], "bl_o1")
    out = node("Clip", [node("Concat", [o0, o1], "bl_o", axis=0), lo, hi], "bl_out")
    node("Cast", [out], "action", to=TensorProto.FLOAT)
    types = {"double": f64, "int64": i64}
    ios = [(nm, types[t], [bl[size] if size else 1]) for nm, t, size, _ in BASELINE_STATE]
    return ios, [(f"{nm}_out", t, shape) for nm, t, shape in ios]


class OnnxController:
    """``policy.onnx`` through onnxruntime as a per-tick controller (state kept here)."""

    def __init__(self, path: Path, spec_json: dict | None = None):
        import onnxruntime as ort

        so = ort.SessionOptions()
        so.intra_op_num_threads = 1
        so.inter_op_num_threads = 1
        so.log_severity_level = 3  # errors only
        self.sess = ort.InferenceSession(str(path), so, providers=["CPUExecutionProvider"])
        self.inputs = {i.name: (i.shape, i.type) for i in self.sess.get_inputs()}
        self.n_fed = int(self.inputs["obs"][0][0])
        self.outputs = [o.name for o in self.sess.get_outputs()]
        self.reset()

    def reset(self) -> None:
        """All state zeros (the started flag 0 selects the first-tick values)."""
        types = {"tensor(int64)": np.int64, "tensor(double)": np.float64}
        self.state = {k: np.zeros(shape, types.get(t, np.float32))
                      for k, (shape, t) in self.inputs.items() if k != "obs"}

    def step(self, obs: np.ndarray) -> np.ndarray:
        res = self.sess.run(self.outputs, {"obs": np.asarray(obs, np.float32), **self.state})
        out = dict(zip(self.outputs, res))
        self.state = {k: out[f"{k}_out"] for k in self.state}
        return out["action"]


# --------------------------------------------------------------------------------------- C
def _cf(v: float) -> str:
    """A C float literal that reads back to the same float32 (9 significant digits)."""
    t = f"{float(np.float32(v)):.9g}"
    if not any(c in t for c in ".en"):
        t += ".0"
    return t + "f"


def _c_array(name: str, a: np.ndarray) -> str:
    flat = np.asarray(a, np.float32).reshape(-1)
    body = ",\n    ".join(", ".join(_cf(v) for v in flat[i:i + 6])
                          for i in range(0, flat.size, 6))
    return f"static const float {name}[{flat.size}] = {{\n    {body}\n}};\n"


def write_c(spec: ExportSpec, out: Path) -> None:
    """``policy.h`` and ``policy.c`` (C99, libm only: tanhf/expf/erff/fabsf)."""
    n, H, A, k_fb = spec.n_obs, spec.history, spec.agent_dim, len(spec.fed_back)
    dense = [lay for lay in spec.layers if lay[0] == "dense"]
    width = max(max(lay[1].shape[0] for lay in dense), spec.n_in)
    bl = spec.baseline
    bl_defs = bl_fields = ""
    if bl is not None:
        bl_defs = (f"/* the folded baseline {bl['name']}: the delta-F detector's windows [samples] */\n"
                   f"#define HAPTICGYM_DF_N0 {bl['n0']}\n#define HAPTICGYM_DF_ND {bl['nd']}\n\n")
        bl_fields = """    /* the loadcell_deltaF baseline (double, as the Python reference computes it) */
    double df_f[HAPTICGYM_DF_ND];   /* ring: the last Nd offset-free forces F */
    double df_d[HAPTICGYM_DF_N0];   /* ring: the last N0 differences D = F_k - F_(k-Nd) */
    double df_k;                    /* eq. 6 running sum: dt * (sum of the last N0 D) */
    double off_sum, off_n;          /* offset calibration: sum and count of the readings */
    double t_on;                    /* time since the brake branch was entered [s] */
    unsigned int df_fpos, df_dpos;  /* ring positions (the oldest entry) */
    int calibrated;                 /* 1 once the offset calibration has ended */
    int released;                   /* the dF release latch */
    int brake_on;                   /* 1 while in the brake branch */
"""
    if spec.partition is not None and spec.partition["outward"]:
        bl_fields += """    /* the outward brake gate (wrappers.OutwardGate, double as in Python) */
    double og_sgn;                  /* sgn(tau_d) of the previous tick (0: no contact) */
    double og_p;                    /* the play operator's upper edge on the depth [rad] */
    int og_in;                      /* 1 while the brake may hold (last pushed in) */
"""
    hdr = f"""/* hapticgym partitioner {spec.name}: {spec.algo} on preset {spec.preset},
 * {spec.control_rate:g} Hz control loop. Generated by `hapticgym export`; see README.md.
 *
 * Call hapticgym_policy_reset() at the start of every episode (contact session), then
 * hapticgym_policy_step() once per control tick with the measured fields in this order:
{chr(10).join(f" *   obs[{i}] = {f} [{UNITS.get(f, '-')}]" for i, f in enumerate(spec.inputs))}
 * It writes action[0] = brake, action[1] = motor, each in [-1, 1] (README.md).{(chr(10) + " * The network also sees " + ", ".join(spec.fed_back) + ": the previous commands, kept in the state.") if k_fb else ""}
 */
#ifndef HAPTICGYM_POLICY_H
#define HAPTICGYM_POLICY_H

#ifdef __cplusplus
extern "C" {{
#endif

#define HAPTICGYM_N_OBS {spec.n_fed}      /* fields fed per tick (obs[]) */
#define HAPTICGYM_N_FEATURES {n} /* fields the network sees per frame (obs + the last action) */
#define HAPTICGYM_N_LAST {max(k_fb, 1)}
#define HAPTICGYM_N_ACTION 2
#define HAPTICGYM_HISTORY {H}
#define HAPTICGYM_ACTION_REPEAT {spec.action_repeat}
#define HAPTICGYM_AGENT_DIM {A}
#define HAPTICGYM_CONTROL_RATE_HZ {spec.control_rate:g}

{bl_defs}typedef struct {{
    float hist[HAPTICGYM_HISTORY * HAPTICGYM_N_FEATURES]; /* scaled observations, oldest first */
    float held[HAPTICGYM_AGENT_DIM];                 /* the agent's action held between decisions */
    float last[HAPTICGYM_N_LAST];                    /* {', '.join(spec.fed_back) or 'unused'} */
    unsigned int phase;                              /* tick within the action repeat, 0 = decide */
    int started;                                     /* 0 until the first tick of the episode */
{bl_fields}}} hapticgym_state;

void hapticgym_policy_reset(hapticgym_state *s);
void hapticgym_policy_step(const float *obs, float *action, hapticgym_state *s);
unsigned long hapticgym_state_size(void);

#ifdef __cplusplus
}}
#endif
#endif
"""
    parts = ["/* Generated by `hapticgym export` (see policy.h, README.md). C99, libm only. */\n",
             "#include <math.h>\n#include <string.h>\n#include \"policy.h\"\n\n"]
    if spec.scale is not None:
        parts.append(_c_array("OBS_SCALE", spec.scale))
    if k_fb:
        parts.append(_c_array("LAST_INIT", [FED_BACK[f][0] for f in spec.fed_back]))
    for i, lay in enumerate(dense):
        parts.append(f"/* layer {i}: {lay[1].shape[1]} -> {lay[1].shape[0]}, weights transposed "
                     f"[in][out] */\n")
        parts.append(_c_array(f"WT{i}", lay[1].T))
        parts.append(_c_array(f"B{i}", lay[2]))
    for i, lay in enumerate(dense):
        o, n_i = lay[1].shape
        # y = W x + b, each y[i] summed in input order; the loop over the outputs has a
        # constant trip count and no aliasing, so cc -O2 vectorizes it without reordering sums
        parts.append(f"""
static void dense{i}(const float *restrict x, float *restrict y)
{{
    int i, j;
    for (i = 0; i < {o}; ++i)
        y[i] = 0.0f;
    for (j = 0; j < {n_i}; ++j) {{
        const float xj = x[j];
        const float *restrict w = WT{i} + j * {o};
        for (i = 0; i < {o}; ++i)
            y[i] += w[i] * xj;
    }}
    for (i = 0; i < {o}; ++i)
        y[i] += B{i}[i];
}}
""")
    parts.append(f"""
#define WIDTH {width}

static float clipf(float x, float lo, float hi) {{ return x < lo ? lo : (x > hi ? hi : x); }}

void hapticgym_policy_reset(hapticgym_state *s)
{{
    memset(s, 0, sizeof(*s));
}}

unsigned long hapticgym_state_size(void) {{ return (unsigned long)sizeof(hapticgym_state); }}

static void actor(const float *in, float *out)
{{
    float buf_a[WIDTH], buf_b[WIDTH];
    float *x = buf_a, *y = buf_b, *t;
    int i;
    memcpy(x, in, sizeof(float) * {spec.n_in});
""")
    k = 0
    dim = spec.n_in
    for lay in spec.layers:
        if lay[0] == "dense":
            o = lay[1].shape[0]
            parts.append(f"    dense{k}(x, y); t = x; x = y; y = t;\n")
            dim, k = o, k + 1
        else:
            kind, par = lay[1], lay[2]
            expr = {"tanh": "tanhf(v)", "relu": "(v > 0.0f ? v : 0.0f)",
                    "elu": f"(v > 0.0f ? v : {_cf(par)} * (expf(v) - 1.0f))",
                    "leaky_relu": f"(v > 0.0f ? v : {_cf(par)} * v)",
                    "silu": "(v / (1.0f + expf(-v)))",
                    "gelu": "(0.5f * v * (1.0f + erff(v * 0.70710678f)))"}[kind]
            parts.append(f"    for (i = 0; i < {dim}; ++i) {{ float v = x[i]; x[i] = {expr}; }}\n")
    squash = "tanhf(x[i])" if spec.squash == "tanh" else "clipf(x[i], -1.0f, 1.0f)"
    parts.append(f"    for (i = 0; i < {A}; ++i) out[i] = {squash};\n    (void)y;\n}}\n")
    scale_line = (f"            o[i] = clipf(x[i] / OBS_SCALE[i], {-CLIP:.1f}f, {CLIP:.1f}f);"
                  if spec.scale is not None else "            o[i] = x[i];")
    fill = ("    for (i = 0; i < HAPTICGYM_N_OBS; ++i)\n        x[i] = obs[i];\n")
    for j, f in enumerate(spec.fed_back):
        fill += (f"    x[HAPTICGYM_N_OBS + {j}] = s->started ? s->last[{j}] : LAST_INIT[{j}];"
                 f" /* {f} */\n")
    parts.append(f"""
void hapticgym_policy_step(const float *obs, float *action, hapticgym_state *s)
{{
    int i;{chr(10) + "    const int first = !s->started;" if bl is not None else ""}
    float x[HAPTICGYM_N_FEATURES]; /* the measured fields, then the fed-back last action */
{fill}    if (s->phase == 0) {{ /* a decision tick: new history sample, new agent action */
        float o[HAPTICGYM_N_FEATURES];
        for (i = 0; i < HAPTICGYM_N_FEATURES; ++i)
{scale_line}
        if (!s->started) {{
            for (i = 0; i < HAPTICGYM_HISTORY; ++i)
                memcpy(s->hist + i * HAPTICGYM_N_FEATURES, o, sizeof(o));
        }} else {{
            memmove(s->hist, s->hist + HAPTICGYM_N_FEATURES,
                    sizeof(float) * (HAPTICGYM_HISTORY - 1) * HAPTICGYM_N_FEATURES);
            memcpy(s->hist + (HAPTICGYM_HISTORY - 1) * HAPTICGYM_N_FEATURES, o, sizeof(o));
        }}
        actor(s->hist, s->held);
    }}
    s->started = 1;
    s->phase = (s->phase + 1) % HAPTICGYM_ACTION_REPEAT;
""")
    store = "".join(f"    s->last[{j}] = action[{FED_BACK[f][1]}];\n"
                    for j, f in enumerate(spec.fed_back))
    if bl is not None:
        parts.append(_c_baseline(bl) + store + "}\n")
    elif spec.partition is None:
        parts.append("    action[0] = s->held[0];\n    action[1] = s->held[1];\n" + store + "}\n")
    else:
        p = spec.partition
        motor = (f"x[{p['i_tau']}] - x[{p['i_brake']}]" if p["i_brake"] >= 0
                 else f"(1.0f - f) * x[{p['i_tau']}]")
        tb, td, om = (f"x[{p['i_gate']}]", f"x[{p['i_tau']}]", f"x[{p['i_omega']}]")
        gate = (f"        /* brake gate: the measured brake torque can render tau_d */\n"
                f"        if (!(({tb} > 0.0f && {td} > 0.0f) || ({tb} < 0.0f && {td} < 0.0f) ||\n"
                f"              ({tb} == 0.0f && (({td} > 0.0f && {om} < 0.0f) ||\n"
                f"                                ({td} < 0.0f && {om} > 0.0f)))))\n"
                f"            brake = 0.0f;\n" if p["i_gate"] >= 0 else "")
        if p["outward"]:
            gate += f"""        {{ /* outward gate (wrappers.OutwardGate), in double */
            const double td = (double)x[{p['i_tau']}], th = (double)x[{p['i_theta']}];
            const double sg = (double)((td > 0.0) - (td < 0.0));
            const double xx = -sg * th;
            const int nw = sg != s->og_sgn;
            const double p0 = nw ? xx : s->og_p;
            const int in0 = s->og_in || nw;
            const int deeper = xx > p0;
            const int outside = xx < p0 - {_cd(p['release_distance'])};
            s->og_p = deeper ? xx : (outside ? xx + {_cd(p['release_distance'])} : p0);
            s->og_in = deeper || (in0 && !outside);
            s->og_sgn = sg;
            if (!(s->og_in || sg == 0.0))
                brake = 0.0f;
        }}
"""
        resid = (f"        motor += s->held[1] * {_cf(p['residual_scale'] * spec.motor_max_output_torque)};\n"
                 if p["residual"] else "")
        if p["residual"] and p["residual_in_contact_only"]:
            resid = f"        if (x[{p['i_tau']}] != 0.0f)\n    " + resid
        parts.append(f"""    {{ /* partition: brake fraction f of |tau_d| to the brake, the motor the rest */
        float f = (s->held[0] + 1.0f) * 0.5f;
        float brake = f * fabsf(x[{p['i_tau']}]);
{gate}        float motor = {motor};
{resid}        action[0] = clipf(brake * 2.0f / {_cf(spec.brake_rated_torque)} - 1.0f, -1.0f, 1.0f);
        action[1] = clipf(motor / {_cf(spec.motor_max_output_torque)}, -1.0f, 1.0f);
    }}
{store}}}
""")
    if bl is not None:  # the helpers go before the step function
        # the baseline equals the Python only without fused multiply-adds (GCC: -std=c99 or
        # -ffp-contract=off; it warns on this pragma, so it is for clang only)
        parts.insert(2, "#if defined(__clang__)\n#pragma STDC FP_CONTRACT OFF\n#endif\n\n")
        i = next(j for j, p in enumerate(parts) if p.startswith("\nvoid hapticgym_policy_step"))
        parts.insert(i, C_BASELINE_HELPERS)
    (out / "policy.h").write_text(hdr)
    (out / "policy.c").write_text("".join(parts))


def _cd(v: float) -> str:
    """A C double literal that reads back to the same float64."""
    t = repr(float(v))
    return t if any(c in t for c in ".e") else t + ".0"


C_BASELINE_HELPERS = """
static double clipd(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }
static double sgnd(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }
"""


def _c_baseline(bl: dict) -> str:
    """The step's tail for a residual on loadcell_deltaF: the baseline on this tick's raw
    observation (double, operation for operation as baselines/loadcell_deltaF.py), then the
    residual (wrappers.residual_on_baseline)."""
    dt = _cd(bl["dt"])
    if bl["latch"]:
        clear = f"mag == 0.0 || -sgnd(tau) * w > {_cd(bl['reengage_speed'])}"
    else:
        clear = "1"
    h = (f"exp({_cd(-bl['beta'])} * s->t_on)" if np.isfinite(bl["beta"]) else "0.0")
    sc, sm = _cd(bl["residual_scale"]), _cd(bl["residual_motor_scale"])
    if bl["form"] == "relative":
        f0 = f"1.0 + {sc} * a0"
        if bl.get("residual_brake_max") is not None:  # the largest factor on the brake
            f0 = f"fmin({f0}, {_cd(bl['residual_brake_max'])})"
        resid = f"""        double u = clipd(0.5 * (g0 + 1.0) * ({f0}), 0.0, 1.0);
        action[0] = (float)clipd(2.0 * u - 1.0, -1.0, 1.0);
        action[1] = (float)clipd(g1 * clipd(1.0 + {sm} * a1, 0.0, 1.0), -1.0, 1.0);
"""
    else:
        resid = f"""        action[0] = (float)clipd(g0 + {sc} * a0, -1.0, 1.0);
        action[1] = (float)clipd(g1 + {sm} * a1, -1.0, 1.0);
"""
    return f"""    {{ /* the loadcell_deltaF baseline on this tick's raw observation, then the residual */
        const double tau = (double)x[{bl['i_tau']}], w = (double)x[{bl['i_omega']}];
        const double raw = (double)x[{bl['i_force']}];
        double F, D, dF, mag, brake, motor, g0, g1, a0, a1;
        if (!s->calibrated) {{ /* offset: mean reading with the brake off, before any contact */
            if (tau == 0.0 && !s->brake_on) {{
                s->off_sum += raw;
                s->off_n += 1.0;
            }} else {{
                s->calibrated = 1;
            }}
        }}
        F = raw - (s->off_n > 0.0 ? s->off_sum / s->off_n : 0.0);
        if (first) /* start from rest: the past equals the first sample */
            for (i = 0; i < HAPTICGYM_DF_ND; ++i)
                s->df_f[i] = F;
        D = F - s->df_f[s->df_fpos];                       /* F_k - F_(k-Nd) */
        s->df_f[s->df_fpos] = F;
        s->df_fpos = (s->df_fpos + 1) % HAPTICGYM_DF_ND;
        s->df_k += {dt} * (D - s->df_d[s->df_dpos]);    /* eq. 6, running sum */
        s->df_d[s->df_dpos] = D;
        s->df_dpos = (s->df_dpos + 1) % HAPTICGYM_DF_N0;
        dF = -s->df_k * sgnd(F);                           /* eq. 7 */
        mag = fabs(tau);
        if (dF >= {_cd(bl['alpha'])})
            s->released = 1;
        else if ({clear})
            s->released = 0;
        if (-tau * w >= 0.0 && !s->released && mag > 0.0) {{ /* eq. 8: the brake branch */
            double tau_bs = mag - {_cd(bl['tau_bm'])};         /* eq. 3 */
            if (!(tau_bs > 0.0))
                tau_bs = 0.0;
            s->t_on = s->brake_on ? s->t_on + {dt} : 0.0;
            s->brake_on = 1;
            brake = mag - tau_bs;                          /* eq. 4, h(t) of eq. 5 */
            motor = (tau_bs + brake * {h}) * sgnd(tau);
        }} else {{
            s->brake_on = 0;
            brake = 0.0;
            motor = tau;
        }}
        /* the baseline's env action, rounded to float as its predict() returns it */
        g0 = (double)(float)clipd(2.0 * brake / {_cd(bl['rated'])} - 1.0, -1.0, 1.0);
        g1 = (double)(float)clipd(motor / {_cd(bl['tm'])}, -1.0, 1.0);
        a0 = clipd((double)s->held[0], -1.0, 1.0);
        a1 = clipd((double)s->held[1], -1.0, 1.0);
{resid}    }}
"""


BENCH_C = r"""
#include <time.h>
#include "policy.h"
/* ns per hapticgym_policy_step over n observations, reps passes (state reset each pass) */
double hapticgym_bench(const float *obs, int n, int reps, float *last)
{
    struct timespec t0, t1;
    hapticgym_state s;
    int r, i;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (r = 0; r < reps; ++r) {
        hapticgym_policy_reset(&s);
        for (i = 0; i < n; ++i)
            hapticgym_policy_step(obs + (long)i * HAPTICGYM_N_OBS, last, &s);
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    return ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / ((double)n * reps);
}
/* ns per decision tick (the network runs): a reset before every step */
double hapticgym_bench_decide(const float *obs, int n, int reps, float *last)
{
    struct timespec t0, t1;
    hapticgym_state s;
    int r, i;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (r = 0; r < reps; ++r) {
        for (i = 0; i < n; ++i) {
            hapticgym_policy_reset(&s);
            hapticgym_policy_step(obs + (long)i * HAPTICGYM_N_OBS, last, &s);
        }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    return ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / ((double)n * reps);
}
"""


def compile_c(out: Path, build_dir: Path, cc: str = "cc") -> Path:
    """Compile ``policy.c`` (+ a timing harness) with ``cc -O2 -std=c99`` into a shared
    library; returns its path. Warnings are errors (``-Wall -Wextra -Werror``)."""
    if shutil.which(cc) is None:
        raise ConfigError(f"export: no C compiler {cc!r} on PATH")
    build_dir.mkdir(parents=True, exist_ok=True)
    (build_dir / "bench.c").write_text(BENCH_C)
    lib = build_dir / "libhapticgym_policy.so"
    cmd = [cc, "-O2", "-std=c99", "-D_POSIX_C_SOURCE=199309L", "-Wall", "-Wextra", "-Werror",
           "-pedantic", "-shared", "-fPIC", "-I", str(out), str(out / "policy.c"),
           str(build_dir / "bench.c"), "-o", str(lib), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise ConfigError(f"export: {' '.join(cmd[:2])} failed: {r.stderr.strip().splitlines()[0]}")
    return lib


class CController:
    """The compiled C function through ctypes as a per-tick controller."""

    def __init__(self, lib_path: Path, n_obs: int):
        self.lib = ctypes.CDLL(str(lib_path))
        self.lib.hapticgym_state_size.restype = ctypes.c_ulong
        self.state = ctypes.create_string_buffer(int(self.lib.hapticgym_state_size()))
        self.lib.hapticgym_bench.restype = ctypes.c_double
        self.lib.hapticgym_bench_decide.restype = ctypes.c_double
        self.n_fed = n_obs
        self.obs = (ctypes.c_float * n_obs)()
        self.act = (ctypes.c_float * 2)()
        self.reset()

    def reset(self) -> None:
        self.lib.hapticgym_policy_reset(self.state)

    def step(self, obs: np.ndarray) -> np.ndarray:
        self.obs[:] = [float(v) for v in np.asarray(obs, np.float32)]
        self.lib.hapticgym_policy_step(self.obs, self.act, self.state)
        return np.array(self.act[:], np.float32)

    def bench_ns(self, obs: np.ndarray, reps: int = 20, decide: bool = False) -> float:
        """Mean ns per ``hapticgym_policy_step`` over the observations (timed in C); with
        ``decide`` every call is a decision tick (the network runs)."""
        a = np.ascontiguousarray(obs, np.float32)
        last = (ctypes.c_float * 2)()
        fn = self.lib.hapticgym_bench_decide if decide else self.lib.hapticgym_bench
        return float(fn(a.ctypes.data_as(ctypes.POINTER(ctypes.c_float)), int(a.shape[0]),
                        int(reps), last))

    def bench_best_ns(self, obs: np.ndarray, decide: bool = True, chunk: int = 200,
                      trials: int = 40) -> float:
        """The fastest of ``trials`` timings of ``chunk`` consecutive ticks [ns per tick]: the
        function's own cost, with little of the time other processes take on a shared CPU."""
        a = np.ascontiguousarray(obs, np.float32)
        starts = np.linspace(0, max(len(a) - chunk, 0), trials).astype(int)
        return min(self.bench_ns(a[s:s + chunk], reps=1, decide=decide) for s in starts)


class ControllerPolicy:
    """An exported controller (C or ONNX) as a policy for the evaluation code: ``reset()``,
    ``predict(obs)`` on the env's observation (``select``: the model's fields in it)."""

    def __init__(self, ctrl, select=None, name: str = "export"):
        self.ctrl, self.select, self.name = ctrl, select, name

    def reset(self) -> None:
        self.ctrl.reset()

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, np.float32).reshape(-1)
        if self.select is not None:
            obs = obs[self.select]
        return self.ctrl.step(obs), state


# ------------------------------------------------------------------------------- recording
def record(agent: AgentPolicy, env, n_ticks: int, seed: int) -> dict:
    """Run the SB3 policy (through its wrappers) on the bare env for ``n_ticks`` control ticks
    (episodes seeded ``seed, seed + 1, ...``); returns the raw observations of the model's
    fields, the episode-start flags and the policy's env actions."""
    fields = tuple(agent.fields)
    env_fields = tuple(env.unwrapped.obs_fields)
    sel = np.array([env_fields.index(f) for f in fields])
    obs_l, start_l, act_l = [], [], []
    ep = 0
    while len(obs_l) < n_ticks:
        obs, _ = env.reset(seed=seed + ep)
        agent.reset()
        ep += 1
        first, done = True, False
        while not done and len(obs_l) < n_ticks:
            a, _ = agent.predict(obs, deterministic=True)
            obs_l.append(np.asarray(obs, np.float32)[sel])
            start_l.append(first)
            act_l.append(np.asarray(a, np.float32))
            first = False
            obs, _, term, trunc, _ = env.step(a)
            done = term or trunc
    return {"obs": np.array(obs_l), "start": np.array(start_l), "action": np.array(act_l),
            "episodes": ep}


def replay(ctrl, rec: dict) -> np.ndarray:
    """The controller's actions on the recorded observations (reset at each episode start)."""
    out = np.empty_like(rec["action"])
    for i, (o, s) in enumerate(zip(rec["obs"], rec["start"])):
        if s:
            ctrl.reset()
        out[i] = ctrl.step(o[:ctrl.n_fed])  # the measured fields; the last action is state
    return out


def time_onnx(ctrl: OnnxController, obs: np.ndarray, n: int = 5000) -> float:
    """Mean wall time per tick of ``session.run`` from Python [µs] (one thread)."""
    ctrl.reset()
    m = min(n, len(obs))
    t0 = time.perf_counter()
    for i in range(m):
        ctrl.step(obs[i, :ctrl.n_fed])
    return (time.perf_counter() - t0) / m * 1e6


# --------------------------------------------------------------------------------- README
def readme(spec: ExportSpec, source: str, check: dict | None) -> str:
    rows = "\n".join(f"| {i} | `{f}` | {UNITS.get(f, '-')} | {MEANING.get(f, '')} |"
                     for i, f in enumerate(spec.inputs))
    p, bl = spec.partition, spec.baseline
    bl_rows = bl_fold = ""
    if bl is not None:
        if bl["form"] == "relative":
            f0 = f"1 + {bl['residual_scale']:g} * a0"
            if bl.get("residual_brake_max") is not None:
                f0 = f"min({f0}, {bl['residual_brake_max']:g})"
            form = (f"relative: the baseline's brake request `u = (b0 + 1)/2` becomes "
                    f"`clip(u * ({f0}), 0, 1)`, its motor command "
                    f"`b1 * clip(1 + {bl['residual_motor_scale']:g} * a1, 0, 1)`")
        else:
            form = (f"absolute: `b + ({bl['residual_scale']:g}, "
                    f"{bl['residual_motor_scale']:g}) * a`")
        act = (f"Folded in: the baseline `{bl['name']}` (Load-cell paper eq. 3-8) runs on every "
               f"tick's raw observation and gives its action `b`; the network's held action "
               f"`a` changes it ({form}), clipped to [-1, 1].")
        bl_fold = (f"\n- the baseline `{bl['name']}`, every tick: the load-cell offset (the mean "
                   "reading while the brake is off before the first contact), the delta-F "
                   f"detector (windows N0 = {bl['n0']}, Nd = {bl['nd']} samples, threshold alpha "
                   f"= {bl['alpha']:.6g} N·m·s), the release latch (cleared by contact ending or "
                   f"an inward speed above {bl['reengage_speed']:.6g} rad/s), the brake branch "
                   f"with h(t) = exp(-{bl['beta']:g} t) and the brake saturation "
                   f"{bl['tau_bm']:g} N·m; computed in double (float64), as in Python.")
        sizes = {"nd": bl["nd"], "n0": bl["n0"]}
        bl_rows = "".join(
            f"\n| {what} | `{nm}` | `{nm}` -> `{nm}_out` | "
            f"{'float64' if t == 'double' else 'int64'}[{sizes[n] if n else 1}] |"
            for nm, t, n, what in BASELINE_STATE)
    elif p is None:
        act = ("The network's action is the env action directly (raw action mode).")
    else:
        motor = ("`tau_d - brake_torque` (the measured brake torque)" if p["i_brake"] >= 0
                 else "`(1 - f) * tau_d`")
        if p["residual"]:
            motor += (f" + `a1 * {p['residual_scale']:g} * {spec.motor_max_output_torque:g}` N·m "
                      "(residual motor torque" + (", only while `tau_d` is not 0" if
                                                   p["residual_in_contact_only"] else "")
                      + ")")
        gate = (" The brake request is zero on every tick the measured brake torque cannot "
                "render `tau_d` (it has the other sign, or it is zero while the handle does not "
                "move against `tau_d`)." if p["i_gate"] >= 0 else "")
        if p["outward"]:
            bl_rows = ("\n| outward gate: sgn(tau_d) of the previous tick | `og_sgn` | `og_sgn` -> "
                       "`og_sgn_out` | float64[1] |\n| outward gate: the play operator's edge on "
                       "the depth [rad] | `og_p` | `og_p` -> `og_p_out` | float64[1] |\n"
                       "| outward gate: 1 while the brake may hold | `og_in` | `og_in` -> "
                       "`og_in_out` | int64[1] |")
            gate += (" The brake request is zero while the handle has moved out of the object by "
                     f"more than {p['release_distance']:g} rad since it last moved in (a play "
                     "operator on the depth -sgn(tau_d) theta, restarted when sgn(tau_d) "
                     "changes; state `og_sgn`, `og_p`, `og_in`, all zero at the reset).")
        act = (f"Folded in: the brake fraction `f = (a0 + 1)/2` of `|tau_d|` goes to the brake, "
               f"the motor renders {motor}; both mapped to [-1, 1] as in the table above.{gate}")
    dt_us = 1e6 / spec.control_rate
    fb = last_row = ""
    if spec.fed_back:
        last_row = (f"\n| the last action ({', '.join(spec.fed_back)}) | `last` | `last` -> "
                    f"`last_out` | float[{len(spec.fed_back)}] |")
        fb = (f" The network also sees {', '.join(f'`{f}`' for f in spec.fed_back)}: the "
              "commands this function returned on the previous tick. They are kept in the state "
              "(`last`), not fed: on the first tick of an episode they take the simulation's "
              "values (`last_brake = -1`, brake off; `last_motor = 0`). If the device limits or "
              "overrides a command, the network still sees the command it gave.")
    chk = ""
    if check:
        chk = f"""
## Check (measured by `hapticgym export` on the exporting machine)

The SB3 policy through its wrappers ran {check['ticks']} control ticks ({check['episodes']}
episodes from seed {check['seed']}) on the run's evaluation env; ONNX (onnxruntime) and the C
function (`cc -O2`) replayed the recorded observations:

| | max abs diff of the action | time per tick |
|---|---|---|
| ONNX (onnxruntime, one thread, `session.run` from Python) | {check['max_abs_diff_onnx']:.3g} | {check['onnxruntime_run_us']:.3g} µs |
| C `hapticgym_policy_step` (mean over all ticks) | {check['max_abs_diff_c']:.3g} | {check['c_step_us']:.3g} µs |
| C, decision ticks only (the network runs) | | {check['c_decision_tick_us']:.3g} µs (fastest 200-tick run: {check['c_decision_tick_best_us']:.3g} µs) |

Tolerance: {check['tolerance']:g}. The times are means over all recorded ticks, measured in C
(`clock_gettime`), on a machine possibly shared with other jobs; the fastest 200-tick run is the
function's own cost with the least interference. The onnxruntime time is one `session.run` per
tick called from Python (it includes the Python call overhead).
"""
    scale = ("`clip(obs / scale, -10, 10)` with the fixed device scales "
             + ", ".join(f"{f} {s:.6g}" for f, s in zip(spec.fields, spec.scale))
             if spec.scale is not None else "none (raw SI values)")
    return f"""# hapticgym partitioner `{spec.name}`

Exported by `hapticgym export` from `{source}` ({spec.algo}, device preset `{spec.preset}`).
The files compute the trained policy's deterministic brake and motor commands from the raw
measured observation, once per control tick at **{spec.control_rate:g} Hz** ({dt_us:g} µs).

| file | what |
|---|---|
| `policy.onnx` | ONNX (opset 17) graph with explicit state inputs/outputs |
| `policy.h`, `policy.c` | C99, weights as `static const float` arrays, libm only (`cc -O2 -c policy.c`, link with `-lm`) |
| `spec.json` | the folded parameters (fields, scales, history, action repeat, partition) |
| `check.json` | the agreement with the SB3 policy and the timings (when checked) |

## Observation: `obs[{spec.n_fed}]`, float32, SI units, in this order

| index | field | unit | meaning |
|---|---|---|---|
{rows}

Feed the device's own measurements (same filtering as the simulated sensors:
`hapticgym.envs.hybrid`), finite values only (the simulation clips each field to its bound; a
NaN would propagate to the commands).{fb}

## Action: `action[2]`, float32 in [-1, 1]

| index | name | maps to |
|---|---|---|
| 0 | brake | brake torque request `(a + 1)/2 * {spec.brake_rated_torque:g}` N·m (rated torque) |
| 1 | motor | motor output torque `a * {spec.motor_max_output_torque:g}` N·m (current drive) |

{act}

## What is folded in

- observation scaling: {scale};
- history: {f"the last {spec.history} scaled observations (taken at decision ticks), oldest first" if spec.history > 1 else "none (the network sees the current scaled observation)"};
- action repeat: the network runs every {spec.action_repeat} ticks (the first tick of an
  episode included), its action is held in between; {'the baseline and the residual run every tick' if bl else "the partition uses every tick's `tau_d`"};
- the network: {' -> '.join(str(ly[1].shape[0]) if ly[0] == 'dense' else ly[1] for ly in spec.layers)}, then {'tanh' if spec.squash == 'tanh' else 'clip to [-1, 1]'}{';' if bl else '.'}{bl_fold}

## State: reset between episodes

Reset the state at the start of every episode (every new contact session, and after a fault):
C `hapticgym_policy_reset(&s)` (zeroes `hapticgym_state`); ONNX: feed zeros (the started flag
0 makes the first tick fill the history and use the first-tick last action).

| state | C field | ONNX input -> output | shape |
|---|---|---|---|
| history of scaled observations | `hist` | `hist` -> `hist_out` | float[{spec.n_in}] |{last_row}
| held agent action | `held` | `held` -> `held_out` | float[{spec.agent_dim}] |
| tick within the action repeat (0 = decide) | `phase` | `phase` -> `phase_out` | int64[1] |
| started flag (0 at the first tick) | `started` | `started` -> `started_out` | int64[1] |{bl_rows}

## C API

```c
#include "policy.h"
hapticgym_state s;
hapticgym_policy_reset(&s);                 /* episode start */
for (;;) {{                                   /* every {dt_us:g} µs */
    float obs[HAPTICGYM_N_OBS] = {{ /* measured fields, order above */ }};
    float action[2];
    hapticgym_policy_step(obs, action, &s);  /* action[0] brake, action[1] motor */
}}
```
{chk}"""


def spec_json(spec: ExportSpec) -> dict:
    return {"name": spec.name, "algo": spec.algo, "preset": spec.preset,
            "control_rate_hz": spec.control_rate, "obs_inputs": list(spec.inputs),
            "obs_units": [UNITS.get(f, "-") for f in spec.inputs],
            "fed_back": list(spec.fed_back), "network_fields": list(spec.fields),
            "obs_scale": None if spec.scale is None else [float(s) for s in spec.scale],
            "obs_clip": CLIP, "history": spec.history, "action_repeat": spec.action_repeat,
            "agent_dim": spec.agent_dim, "squash": spec.squash, "partition": spec.partition,
            "baseline": spec.baseline,
            "brake_rated_torque": spec.brake_rated_torque,
            "motor_max_output_torque": spec.motor_max_output_torque,
            "layers": [[lay[0], *([list(lay[1].shape)] if lay[0] == "dense" else [lay[1], lay[2]])]
                       for lay in spec.layers]}


def export(agent: AgentPolicy, preset, algo: str, name: str, out: Path, source: str,
           env=None, n_check: int = 10_000, check_seed: int = 0) -> dict:
    """Write policy.onnx, policy.h/.c, spec.json and README.md into ``out``; with ``env`` (the
    run's evaluation env), check ONNX and C against the SB3 policy on ``n_check`` recorded
    ticks and time both. Returns the check results (also in ``out/check.json``)."""
    out.mkdir(parents=True, exist_ok=True)
    spec = extract(agent, preset, algo, name)
    write_onnx(spec, out / "policy.onnx")
    write_c(spec, out)
    (out / "spec.json").write_text(json.dumps(spec_json(spec), indent=1))
    check = None
    if env is not None:
        rec = record(agent, env, n_check, check_seed)
        onnx_ctrl = OnnxController(out / "policy.onnx")
        d_onnx = float(np.max(np.abs(replay(onnx_ctrl, rec) - rec["action"])))
        with tempfile.TemporaryDirectory() as tmp:
            c_ctrl = CController(compile_c(out, Path(tmp)), spec.n_fed)
            d_c = float(np.max(np.abs(replay(c_ctrl, rec) - rec["action"])))
            fed = rec["obs"][:, :spec.n_fed]
            c_ns = c_ctrl.bench_ns(fed)
            c_dec_ns = c_ctrl.bench_ns(fed, decide=True)
            c_best_ns = c_ctrl.bench_best_ns(fed, decide=True)
        onnx_us = time_onnx(onnx_ctrl, rec["obs"])
        check = {"ticks": int(len(rec["obs"])), "episodes": int(rec["episodes"]),
                 "seed": check_seed, "max_abs_diff_onnx": d_onnx, "max_abs_diff_c": d_c,
                 "tolerance": TOL, "c_step_us": round(c_ns / 1e3, 3),
                 "c_decision_tick_us": round(c_dec_ns / 1e3, 3),
                 "c_decision_tick_best_us": round(c_best_ns / 1e3, 3),
                 "onnxruntime_run_us": round(onnx_us, 2)}
        (out / "check.json").write_text(json.dumps(check, indent=1))
        if d_onnx > TOL or d_c > TOL:
            raise ConfigError(f"export: check failed: max abs diff ONNX {d_onnx:.3g}, C "
                              f"{d_c:.3g} > {TOL:g} (files left in {out})")
    (out / "README.md").write_text(readme(spec, source, check))
    return check or {}
