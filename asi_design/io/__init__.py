"""Reading and writing floor plans: the only place that imports pxr, ifcopenshell or yaml.

``load_plan(path)`` picks a loader by file suffix from the loader registry; ``save_plan`` a writer.
Loaders are registered by name so plugins can add formats.
"""
