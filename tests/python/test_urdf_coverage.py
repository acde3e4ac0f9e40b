"""Every URDF of example-robot-data read by legstiff and by Pinocchio, with the table printed. Each file must either
agree with Pinocchio (M and h at random states, to 1e-9), or be one of the documented differences:
- a `continuous` joint is (cos, sin) in both, so nq must agree too, and the configuration ops with it;
- a file with a body no rigid body can be (an indefinite inertia, a massless moving subtree) is rejected with a
  message naming the body, where Pinocchio loads it. The opt-in repair then loads it, with the massless joints
  locked and round-off moments clamped, and must agree with Pinocchio's model locked the same way."""
import os
import re
from importlib.metadata import distribution

import numpy as np
import pinocchio as pin
import pytest

import legstiff

ROOT = str(distribution("example-robot-data").locate_file("cmeel.prefix/share/example-robot-data/robots"))
TOL = 1e-9


def urdfs():
    assert os.path.isdir(ROOT), f"example-robot-data is missing: {ROOT}"
    return sorted(os.path.relpath(os.path.join(d, f), ROOT) for d, _, fs in os.walk(ROOT) for f in fs
                  if f.endswith(".urdf"))


def pinocchio_q(ours, pm, q):
    """Pinocchio's configuration for legstiff's q: joints matched by name (a continuous joint's (cos, sin) as is)."""
    out = pin.neutral(pm)
    out[:7] = q[:7]
    for b in ours.bodies[1:]:
        if b.nq == 0:
            continue
        jid = pm.getJointId(b.joint_name)
        iq, nq = pm.idx_qs[jid], pm.nqs[jid]
        assert nq == b.nq, (b.joint_name, nq, b.nq)
        out[iq:iq + nq] = q[b.idx_q:b.idx_q + nq]
    return out


def pinocchio_v_order(ours, pm):
    """legstiff's velocity index of each Pinocchio velocity coordinate."""
    order = np.arange(pm.nv)
    for b in ours.bodies[1:]:
        if b.nv:
            order[pm.idx_vs[pm.getJointId(b.joint_name)]] = b.idx_v
    return order


def locked_like(ours, pm):
    """Pinocchio's model with the joints legstiff's repair locked, at the same positions (0 within the limits)."""
    moving = {b.joint_name for b in ours.bodies if b.nv}
    lock = [jid for jid in range(2, pm.njoints) if pm.names[jid] not in moving]
    q_ref = pin.neutral(pm)
    for jid in lock:
        iq = pm.idx_qs[jid]
        if pm.nqs[jid] == 1:
            q_ref[iq] = min(max(0.0, pm.lowerPositionLimit[iq]), pm.upperPositionLimit[iq])
    return pin.buildReducedModel(pm, lock, q_ref)


def compare(ours, pm, rng):
    pd = pm.createData()
    order = pinocchio_v_order(ours, pm)
    worst = 0.0
    for _ in range(5):
        q = np.array(ours.neutral())
        q[:3] = rng.uniform(-1, 1, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        step = np.zeros(ours.nv)
        step[6:] = rng.uniform(-0.5, 0.5, ours.nv - 6)
        q = ours.integrate(q, step)
        v = rng.uniform(-1, 1, ours.nv)
        pq = pinocchio_q(ours, pm, q)
        pv = v[order]
        # The configuration ops as Pinocchio's (the same body-frame twist for the base).
        q2 = ours.integrate(q, v)
        pq2 = pin.integrate(pm, pq, pv)
        dv = np.empty(ours.nv)
        dv[order] = pin.difference(pm, pq, pq2)
        worst = max(worst, np.abs(pinocchio_q(ours, pm, q2) - pq2).max(), np.abs(ours.difference(q, q2) - dv).max())
        M = pin.crba(pm, pd, pq)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nonLinearEffects(pm, pd, pq, pv)
        ours_M = ours.mass_matrix(q)[np.ix_(order, order)]
        ours_h = ours.nonlinear_effects(q, v)[order]
        worst = max(worst, np.abs(ours_M - M).max() / max(1.0, np.abs(M).max()),
                    np.abs(ours_h - h).max() / max(1.0, np.abs(h).max()))
    return worst


def test_example_robot_data_against_pinocchio(capsys):
    rng = np.random.default_rng(20261217)
    rows, kinds, n_continuous, n_zero_effort = [], {}, 0, 0
    for rel in urdfs():
        path = os.path.join(ROOT, rel)
        try:
            pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        except ValueError as e:  # not a URDF Pinocchio reads (a xacro fragment): legstiff must refuse it too
            with pytest.raises(ValueError) as ours_error:
                legstiff.Model.from_urdf(path, "spatial")
            kinds["not a robot for either"] = kinds.get("not a robot for either", 0) + 1
            rows.append(f"| {rel} | not a robot for either | {str(ours_error.value).splitlines()[0][:90]} |")
            del e
            continue
        continuous = sum(1 for j in pm.joints[2:] if j.nq == 2 and j.nv == 1)
        # effort="0" on a moving joint is an error unless read as unbounded on request (noted per joint).
        zero = re.search(r'effort="0(\.0*)?"', open(path).read()) is not None
        try:
            try:
                ours = legstiff.Model.from_urdf(path, "spatial")
            except ValueError as e:
                if 'effort="0"' not in str(e):
                    raise
                assert zero, (rel, str(e))
                ours = legstiff.Model.from_urdf(path, "spatial", unbounded_zero_effort=True)
                n_zero_effort += 1
            tol = TOL
        except ValueError as e:
            message = str(e).replace(ROOT + "/", "")
            assert "body '" in message or "link '" in message or "joint '" in message, (rel, message)
            try:
                ours = legstiff.Model.from_urdf(path, "spatial", repair=True, unbounded_zero_effort=zero)
            except ValueError as e2:
                assert "the file needs fixing" in str(e2), (rel, str(e2))
                kind, detail = "rejected, even with repair", message.splitlines()[0][:110]
                ours = None
            else:
                # Pinocchio with the same joints locked; the clamped moments are at most 1e-6 kg m^2.
                pm = locked_like(ours, pm)
                tol = 1e-6
        if ours is not None:
            repaired = [n for n in ours.notes if n.startswith("repair:")]
            assert ours.nv == pm.nv, rel
            assert ours.nq == pm.nq, (rel, ours.nq, pm.nq, continuous)
            n_continuous += continuous > 0
            err = compare(ours, pm, rng)
            assert err <= tol, (rel, err)
            kind = "loads with repair" if repaired else "agree"
            detail = f"nv {ours.nv}, nq {ours.nq}, {continuous} continuous, M, h, integrate, difference to {err:.1e}"
            if repaired:
                detail += f"; {len(repaired)} repairs, e.g. {repaired[0][8:80]}"
        kinds[kind] = kinds.get(kind, 0) + 1
        rows.append(f"| {rel} | {kind} | {detail} |")
    with capsys.disabled():
        print("\n| URDF | legstiff against Pinocchio | detail |\n|---|---|---|\n" + "\n".join(rows))
        print("counts:", kinds)
    assert len(rows) >= 60, len(rows)
    # The rejected files are the ones whose bodies no rigid body can be; the repair loads all but one of them.
    assert kinds.get("rejected, even with repair", 0) <= 1 and kinds.get("loads with repair", 0) >= 4, kinds
    assert kinds.get("agree", 0) >= 63, kinds
    assert n_continuous >= 4, n_continuous  # kinova, pr2, tiago_pro, double_pendulum_continuous
    assert n_zero_effort >= 3, n_zero_effort  # the double pendulums and iris: rejected first, then read on request
