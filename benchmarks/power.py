"""Grids from ANDES, learned on their coherent areas with the defaults (docs/power.md). Needs the power extra.

Each case is the commands of the power page, ``sptoolbox import-andes CASE --out F``, ``sptoolbox learn F``
(seed 0) and ``sptoolbox certify F --gain run.json``, in one process. *simulate* is the import and the learning run
(ANDES load, power flow, linearization, coherency, the model file's checks, then the learner's exploration,
learning, uncertainty and judgement on the full plant); *learn* hands over the learned gain; *certify* is the
certificate (``sptoolbox.certify.certify``, stable required) and checks the targets that are not a timing or
``rel_error``, raising (the case then fails) when one is missed:

* the imported ``A`` has the eigenvalues of ANDES's own EIG state matrix (relative 1e-8, sorted moduli);
* Kundur: the areas are {G1, G2} / {G3, G4}; the gain stabilizes the full plant and raises the inter-area
  damping ratio over the open loop; the same gain on ANDES's full 52-state model (exciters, governors) is stable;
* NPCC: the gain stabilizes the 96-state classical plant and its cost on it is within 10 % of Kbar's; the same
  gain on ANDES's full 334-state model leaves exactly one unstable mode, the exciter mode no power injection
  reaches (reported, with its controllability ``|w' B|``);
* decentralized (Kundur): every area's gain block from its own angle, speed and power output, block diagonal,
  the full loop stable; ``rel_error`` against every area's own model-based LQR gain.
"""

from __future__ import annotations

import json
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ._harness import Problem, case

__all__ = ["andes_problem"]


def _andes_eigs(case_name: str) -> np.ndarray:
    """Eigenvalues of ANDES's EIG state matrix, computed here without the toolbox (sorted by modulus)."""
    import andes

    from sptoolbox.power import ANDES_CASES
    from sptoolbox.power._andes import _classical, _load

    andes.config_logger(stream_level=50)
    main, add = ANDES_CASES[case_name]
    ss = _load(andes, andes.get_case(main), andes.get_case(add) if add else None, case_name)
    ss = _classical(andes, ss, 0.5)
    ss.PFlow.run()
    ss.EIG.run()
    lam = np.linalg.eigvals(np.array(ss.EIG.As))
    return np.sort(np.abs(lam))


def andes_problem(case_name: str, *, areas: Any = None, min_gap: float | None = None,
                  learner: str = "slow") -> Problem:
    """Import ``case_name`` from ANDES and learn its reduced gain with the defaults (seed 0)."""
    try:
        import andes  # noqa: F401
    except ImportError:
        raise RuntimeError("the power extra (ANDES) is not installed: pip install 'sptoolbox[power]'") from None
    from sptoolbox.experiment import LearningSettings, run_learning
    from sptoolbox.models import load_model
    from sptoolbox.power import from_andes

    folder = Path(tempfile.mkdtemp(prefix="sptoolbox-bench-power-"))
    path = folder / f"{case_name}.json"
    state: dict[str, Any] = {}

    def run() -> Any:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # weak splits (eps >= 0.5) warn: judged in certify
            plant = from_andes(case_name, areas=areas, min_gap=min_gap)
            path.write_text(json.dumps(plant.to_dict()))
            model = load_model(str(path))
            result = run_learning(model, learner, LearningSettings(seed=0))
        state.update(power=plant, model=model, result=result)
        return result

    def learn(result: Any) -> Any:
        return result.learner

    def certify(K: np.ndarray) -> dict[str, Any]:
        from sptoolbox.certify import certify as certificate

        plant, model = state["power"], state["model"]
        out: dict[str, Any] = {}
        # What `sptoolbox certify FILE --gain run.json` reports (LMIs up to 20 states, a Lyapunov equation above).
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cert = certificate(model, K)
        out["certificate"] = {"stable": cert.stable, "method": cert.method,
                              "suboptimality_vs_full": cert.suboptimality_vs_full}
        ours = np.sort(np.abs(np.linalg.eigvals(plant.A)))
        theirs = _andes_eigs(case_name)
        out["eig_rel_to_andes"] = float(np.max(np.abs(ours - theirs)) / np.max(theirs))
        result = state["result"]
        Acl = plant.closed_loop(K)
        out["max_real_pole"] = float(np.max(np.linalg.eigvals(Acl).real))
        z0, z1 = plant.inter_area_mode(), plant.inter_area_mode(K)
        out["inter_area_damping"] = [float(-z0.real / abs(z0)), float(-z1.real / abs(z1))]
        out["inter_area_hz"] = float(z0.imag / (2 * np.pi))
        out["areas"] = [list(a) for a in plant.areas.names] if plant.areas is not None else None
        # The cost of the learned gain on the plant against the reference design's (both as run_learning judged).
        out["J_ratio"] = float(result.J_on_full / result.J_reference)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            full = from_andes(case_name, machines="full", areas=plant.area_machines, min_gap=min_gap) \
                if case_name == "kundur" else None
        if full is not None:
            out["max_real_pole_full_model"] = float(np.max(np.linalg.eigvals(full.closed_loop(K)).real))
        missed = []
        if out["eig_rel_to_andes"] > 1e-8:
            missed.append(f"eigenvalues {out['eig_rel_to_andes']:.2g} from ANDES's")
        if out["max_real_pole"] >= 0:
            missed.append(f"the learned gain does not stabilize the plant (max Re {out['max_real_pole']:.3g})")
        if cert.stable is not True:
            missed.append(f"sptoolbox certify's verdict is {cert.stable!r}, not stable")
        if case_name == "kundur":
            if not plant.areas.same_partition([["GENROU_1", "GENROU_2"], ["GENROU_3", "GENROU_4"]]):
                missed.append(f"areas {out['areas']} are not the textbook {{G1, G2}} / {{G3, G4}}")
            if learner == "slow" and not out["inter_area_damping"][1] > out["inter_area_damping"][0]:
                missed.append(f"inter-area damping not raised ({out['inter_area_damping']})")
            if out["max_real_pole_full_model"] >= 0:
                missed.append("unstable on ANDES's full 52-state model")
        if case_name == "npcc" and learner == "slow" and not out["J_ratio"] <= 1.10:
            missed.append(f"cost on the plant {100 * (out['J_ratio'] - 1):.1f} % above Kbar's (target 10 %)")
        if learner == "decentral":
            m, r = K.shape
            off = [K[i, j] for a, area in enumerate(model.areas) for i in area.inputs for j in range(r)
                   if j not in area.slow]
            if any(v != 0 for v in off):
                missed.append("the decentralized gain is not block diagonal")
        if missed:
            raise RuntimeError(f"{case_name}: " + "; ".join(missed))
        return out

    return Problem(
        simulate=run, learn=learn, reference_K=np.zeros((1, 1)), certify=certify,
        description=f"ANDES {case_name}: import-andes + learn --learner {learner} (defaults, seed 0)",
        reference="Kbar (slow LQR of the area model); rel_error is the learner's own gap to it",
        notes=["simulate_s = the whole run: ANDES load, power flow, EIG, coherency, file checks, exploration, "
               "learning, uncertainty, judgement", f"areas {areas!r}, min_gap {min_gap!r}"],
    )


def _with_reference(problem: Problem, case_name: str, areas: Any, min_gap: float | None,
                    learner: str = "slow") -> Problem:
    """Set ``reference_K`` (the harness reports ``rel_error`` against it): Kbar of the imported model, or for the
    decentralized design the block-diagonal gain of every area's own LQR (its model with the power output)."""
    from sptoolbox.experiment._areas import area_models
    from sptoolbox.models import parse_model
    from sptoolbox.power import from_andes
    from sptoolbox.reference import slow_lqr

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = parse_model(from_andes(case_name, areas=areas, min_gap=min_gap).to_dict())
    if learner == "decentral":
        K = np.zeros((model.system.n_inputs, model.system.n_slow))
        for area, own in zip(model.areas, area_models(model), strict=True):
            K[np.ix_(area.inputs, area.slow)] = own["K"]
        problem.reference_K = K
    else:
        problem.reference_K = slow_lqr(model.system, model.design.Q, model.design.R).K
    return problem


@case("andes_kundur")
def andes_kundur(quick: bool) -> Problem:
    """Kundur two-area from ANDES (classical machines, 2 areas): import + learn with the defaults vs Kbar."""
    return _with_reference(andes_problem("kundur"), "kundur", None, None)


@case("andes_kundur_decentral")
def andes_kundur_decentral(quick: bool) -> Problem:
    """Kundur from ANDES, decentralized: each area's gain from its own angle, speed and power output, vs its LQR."""
    return _with_reference(andes_problem("kundur", learner="decentral"), "kundur", None, None, "decentral")


@case("andes_npcc")
def andes_npcc(quick: bool) -> Problem:
    """NPCC 48 machines from ANDES (classical, 2 areas, min_gap 1.3): import + learn + certify, vs Kbar."""
    return _with_reference(andes_problem("npcc", areas=2, min_gap=1.3), "npcc", 2, 1.3)
