"""Symmetries of an agent's state space, derived from the prelude's rules.

``symmetry_group(G, g)``, ``sensor_image(g, S, S2)`` and ``action_image(g, A, A2)``
(in the prelude) say how each transform ``g`` of the grid moves sensor cells
and action moves. Here they become, for one agent, the permutation of its
table axes and of its actions for every transform of a group.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from semiotics.errors import ConfigurationError, LogicError

if TYPE_CHECKING:
    from semiotics.logic.inference import Interpretation

__all__ = ["Image", "symmetry_images", "GROUPS"]

GROUPS = ("none", "rotations", "reflections", "dihedral")


@dataclass(frozen=True)
class Image:
    """One transform ``g`` of an agent: ``axes[i]`` is where axis i goes, ``actions[a]`` where action a goes."""

    name: str
    axes: tuple[int, ...]
    actions: tuple[int, ...]


def symmetry_images(interpretation: Interpretation, agent: str, group: str) -> list[Image]:
    """Every transform of ``group`` as axis and action permutations of ``agent``.

    Raises
    ------
    LogicError
        When the agent's sensors are not closed under a transform (a sensor's
        image cell has no sensor of the agent), or an image reads another alphabet.

    Examples
    --------
    >>> from semiotics import load
    >>> from semiotics.logic import evaluate
    >>> images = symmetry_images(evaluate(load("examples/paper.sign")), "typeB", "rotations")
    >>> [(i.name, i.axes, i.actions) for i in images][:2]
    [('identity', (0, 1, 2, 3, 4), (0, 1, 2, 3, 4)), ('rot90', (0, 2, 3, 4, 1), (2, 3, 1, 0, 4))]
    """
    from semiotics.network.actions import agent_actions
    from semiotics.network.mapping import alphabet

    if group not in GROUPS:
        raise ConfigurationError(f"unknown symmetry '{group}'", None, "symmetries: " + ", ".join(GROUPS))
    if group == "none":
        return []
    sign = interpretation.require_model().agent(agent)
    acts = agent_actions(interpretation, agent)
    actions = {name: i for i, name in enumerate(acts.names)}
    order = ["identity", "rot90", "rot180", "rot270", "flip_x", "flip_y", "transpose", "antitranspose"]
    members = sorted({str(g) for grp, g in interpretation.facts("symmetry_group") if grp == group},
                     key=lambda g: (order.index(g) if g in order else len(order), g))
    sensor_images = interpretation.facts("sensor_image")
    action_images = interpretation.facts("action_image")
    alphabets = {s: alphabet(interpretation, s).alphabet for s in sign.sensors}
    images = []
    for g in members:
        axes = []
        for sensor in sign.sensors:
            targets = [str(t) for gg, s, t in sensor_images if gg == g and s == sensor and t in sign.sensors]
            if len(targets) != 1:
                raise LogicError(
                    f"'{agent}' is not symmetric under {g}: sensor {sensor}'s cell maps to "
                    + ("no sensor of the agent" if not targets else f"several sensors ({', '.join(targets)})"),
                    sign.sensor_position(sensor),
                )
            if alphabets[targets[0]] != alphabets[sensor]:
                raise LogicError(f"under {g}, sensor {sensor} maps to {targets[0]}, which reads other objects",
                                 sign.sensor_position(sensor))
            axes.append(sign.sensors.index(targets[0]))
        moves = [0] * len(actions)
        for name, index in actions.items():
            found = [str(b) for gg, a, b in action_images if gg == g and a == name]
            if len(found) != 1 or found[0] not in actions:
                raise LogicError(f"under {g}, action {name} of '{agent}' has no image among its actions", sign.position,
                                 "the symmetry needs the agent's actions to be closed under it (or use symmetry none)")
            moves[index] = actions[found[0]]
        images.append(Image(g, tuple(axes), tuple(moves)))
    return images
