"""Self-contact measured: the `contact_meter` system turns the plant's contact results into one
normal force and one penetration per pair of bodies that can touch, for the logger.

The pairs are every pair of collision geometries SceneGraph would test (the model's filters leave
out exactly the bodies joined by a joint), named by their bodies ("right_hand vs pelvis"; the
pelvis body's shapes include the thighs), in the inspector's order. A pair may touch at several points (a box on a
box): its force is the sum of their normal forces (N) and its penetration the deepest (m).
"""

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort

from adonis_drake.evaluation.contact import depth_column, force_column
from adonis_drake.model import Adonis


def contact_pairs(adonis: Adonis) -> list[tuple[str, str]]:
    """The body pairs that can touch (SceneGraph's collision candidates), as (body A, body B)."""
    plant, inspector = adonis.plant, adonis.scene_graph.model_inspector()
    pairs = []
    for id_a, id_b in inspector.GetCollisionCandidates():
        a, b = (plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name() for g in (id_a, id_b))
        if (a, b) not in pairs and (b, a) not in pairs:
            pairs.append((a, b))
    return pairs


class ContactMeter(LeafSystem):
    """contact_results (the plant's) in; `contact` out: [normal force per pair (N); penetration per pair (m)]."""

    def __init__(self, adonis: Adonis):
        super().__init__()
        self.pairs = contact_pairs(adonis)
        plant = adonis.plant
        self._index = {}
        for k, (a, b) in enumerate(self.pairs):
            ia, ib = plant.GetBodyByName(a).index(), plant.GetBodyByName(b).index()
            self._index[(ia, ib)] = self._index[(ib, ia)] = k
        self._results = self.DeclareAbstractInputPort("contact_results", Value(ContactResults()))
        self.DeclareVectorOutputPort("contact", 2 * len(self.pairs), self._calc)

    def columns(self) -> list[str]:
        """The log's column names of the `contact` output, in its order."""
        return [force_column(*p) for p in self.pairs] + [depth_column(*p) for p in self.pairs]

    def _calc(self, context, output) -> None:
        results: ContactResults = self._results.Eval(context)
        n = len(self.pairs)
        values = np.zeros(2 * n)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            k = self._index[(info.bodyA_index(), info.bodyB_index())]
            point_pair = info.point_pair()
            values[k] += abs(float(info.contact_force() @ point_pair.nhat_BA_W))
            values[n + k] = max(values[n + k], point_pair.depth)
        output.SetFromVector(values)


def add_contact_meter(builder: DiagramBuilder, adonis: Adonis) -> tuple[OutputPort, list[str]]:
    """Adds the `contact_meter` on the plant's contact results; (its output, the log's columns)."""
    meter = builder.AddNamedSystem("contact_meter", ContactMeter(adonis))
    builder.Connect(adonis.plant.get_contact_results_output_port(), meter.GetInputPort("contact_results"))
    return meter.GetOutputPort("contact"), meter.columns()
