"""First-party design elements, registered through the ``asi_design`` entry point like anyone's."""
