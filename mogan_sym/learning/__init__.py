"""Making ``learned/``: fitting effect models on a collected dataset and writing their cards, what
ships (data, configuration) and the named variants tried against each other."""
