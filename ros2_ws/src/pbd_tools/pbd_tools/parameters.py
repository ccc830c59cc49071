"""
One policy for the parameters of every node of the graph.

Each node states its parameters as :class:`Param` entries (default, description, and
what makes a value valid) and declares them with :func:`declare_parameters`:

- **One check for every value.** The checks run in the node's *on-set* callback, which is
  registered before the parameters are declared, so the value a node starts with
  (a default, ``-p name:=value``, a parameter file) passes the same checks as a value set
  at run time (``pbd param set``, ``ros2 param set``).
- **A refused value changes nothing, and says why.** At start-up the node is not built:
  rclpy raises :class:`~rclpy.exceptions.InvalidParameterValueException` with the reason,
  and :func:`pbd_tools.spin.spin_node` ends the process with that sentence and exit code 2
  (the launch files' ``choice`` lists refuse most mistakes even earlier). At run time the
  set fails with the reason (``setting parameter failed: ...``) and the node keeps its value.
- **Validate in on-set, act in post-set.** A node acts on a committed change only, in the
  ``on_change`` callback (rclpy's *post-set* callback, as in ros2/demos'
  ``set_parameters_callback.py``), never while the value may still be refused.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable, Sequence

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult

from .bounded import quote


@dataclass(frozen=True)
class Param:
    """
    One declared parameter and what a valid value is.

    ``choices`` lists the valid values (or is a callable giving them, for lists known only
    at run time, such as the registered strategies); ``minimum``/``maximum`` bound a
    number; ``check(value)`` returns the reason a value is refused, or None.
    """

    name: str
    default: Any
    description: str
    read_only: bool = False
    choices: Sequence[Any] | Callable[[], Sequence[Any]] | None = None
    minimum: float | None = None
    maximum: float | None = None
    check: Callable[[Any], str | None] | None = None

    def valid_choices(self) -> list[Any] | None:
        if self.choices is None:
            return None
        return list(self.choices() if callable(self.choices) else self.choices)

    def refusal(self, value: Any) -> str | None:
        """Why ``value`` is not valid for this parameter, or None when it is."""
        choices = self.valid_choices()
        if choices is not None and value not in choices:
            return (f"unknown {self.name} {quote(value)}; choose one of "
                    f"{', '.join(str(c) for c in choices)}")
        if self.minimum is not None and value < self.minimum:
            return f"{self.name} must be at least {self.minimum:g}, not {quote(value)}"
        if self.maximum is not None and value > self.maximum:
            return f"{self.name} must be at most {self.maximum:g}, not {quote(value)}"
        return self.check(value) if self.check is not None else None

    def descriptor(self) -> ParameterDescriptor:
        constraints = []
        if self.choices is not None and not callable(self.choices):
            constraints.append("one of " + ", ".join(str(c) for c in self.choices))
        if self.minimum is not None:
            constraints.append(f">= {self.minimum:g}")
        if self.maximum is not None:
            constraints.append(f"<= {self.maximum:g}")
        return ParameterDescriptor(description=self.description, read_only=self.read_only,
                                   additional_constraints="; ".join(constraints))


def declare_parameters(node, params: Iterable[Param],
                       on_change: Callable[[list], None] | None = None,
                       report: Callable[[str], None] | None = None) -> dict[str, Any]:
    """
    Declare ``params`` on ``node`` under the policy of the module docstring.

    Return the values the node starts with, by name.

    ``on_change(parameters)`` runs after a run-time change is committed (post-set); it
    is not called for the start-up values. ``report(sentence)`` tells of a refusal
    (default: the node's error log; a node with a status topic also publishes it there).
    """
    params = list(params)
    by_name = {p.name: p for p in params}
    report = report or node.get_logger().error

    def validate(changed) -> SetParametersResult:
        for parameter in changed:
            spec = by_name.get(parameter.name)
            reason = spec.refusal(parameter.value) if spec is not None else None
            if reason is not None:
                report(f"parameter {parameter.name} refused: {reason}")
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(validate)
    for p in params:
        node.declare_parameter(p.name, p.default, p.descriptor())
    if on_change is not None:
        # Registered after the declarations: those are start-up values, not changes.
        node.add_post_set_parameters_callback(
            lambda changed: on_change([c for c in changed if c.name in by_name]))
    return {p.name: node.get_parameter(p.name).value for p in params}
