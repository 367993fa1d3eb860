"""The ground floor: what every stage may import, and nothing of any stage.

Errors (:mod:`~asi_design.core.errors`), name registries with "did you mean"
(:mod:`~asi_design.core.registry`), findings about a plan (:mod:`~asi_design.core.diagnostics`),
atomic file output (:mod:`~asi_design.core.files`), canonical JSON and hashes
(:mod:`~asi_design.core.canonical`), the per-episode random streams
(:mod:`~asi_design.core.streams`), the defaults every layer shares
(:mod:`~asi_design.core.defaults`), ranges kept as dataclass field metadata with one validator
(:mod:`~asi_design.core.fields`), the optional extras and the error naming a missing one
(:mod:`~asi_design.core.extras`) and the package version (:mod:`~asi_design.core.version`).
"""
