"""A cosim component package (template): see docs/components.md in cosim."""
