"""Plan the second hand's support on a simulated chair, confirming it by touch first.

The whole library flow in the holding hand's (EE1) frame: touches of the object (ray-casting
probe), a GPIS of its shape, the COM/weight posterior (here the truth with a small
uncertainty), the support planner, and the plan → touch → re-plan loop that commits EE2 only
to measured surface. Run: ``python examples/support_with_confirmation.py``.
"""

import numpy as np

from heftkit.behaviour import plan_with_confirmation
from heftkit.estimation import PayloadEstimate
from heftkit.planning import SupportPlanner, Workspace
from heftkit.shape import GPIS
from heftkit.sim import MeshToucher, ProbeConfig, get_object, probe_object

obj = get_object("chair")
T_ee1_object = obj.T_ee1_object()  # EE1 at the chair's suggested grasp
g_ee1 = np.array([0.0, 0.0, -9.81])  # gravity in EE1 (the hand upright)

probe = probe_object(obj, ProbeConfig(n_contacts=15), seed=2, T_frame_object=T_ee1_object)
gpis = GPIS().fit(probe.contacts_m, probe.normals, free_m=probe.free_m)
estimate = PayloadEstimate(
    mass_kg=obj.mass_kg,
    mass_std_kg=0.1,
    com_m=T_ee1_object.apply(obj.com_m),
    com_cov_m2=np.eye(3) * 0.005**2,
)
out = plan_with_confirmation(
    SupportPlanner(),
    estimate,
    gpis,
    g_ee1,
    Workspace.around(probe.contacts_m, 0.25),
    probe.contacts_m,
    probe.normals,
    MeshToucher.from_object(obj, T_ee1_object),
)
plan = out.plan
for i, record in enumerate(out.touches, 1):
    met = "met the surface" if record.touch is not None else "free path"
    print(f"confirming touch {i} ({record.target.source}): {met}")
share = plan.predicted_wrench_norm_ee1 / plan.initial_wrench_norm_ee1
print(f"decision: {plan.decision}, confidence {plan.confidence:.2f} ({plan.decision_reason})")
if plan.support_point_m is not None and plan.support_force_n is not None:
    push_n = float(np.linalg.norm(plan.support_force_n))
    print(f"EE2 pushes {push_n:.1f} N at {np.round(plan.support_point_m, 3) + 0.0} m")
    print(f"EE1 keeps {100 * share:.0f} % of its initial wrench norm")
else:
    print(f"no push yet; best candidate {np.round(plan.candidate_point_m, 3) + 0.0} m")
