"""FMI support: import FMUs (:class:`FmuComponent`), build the shipped C FMUs
(:mod:`cosim.fmi.build`), export native components (:mod:`cosim.fmi.export`)."""

from .importer import FmuComponent, FmuState, read_description

__all__ = ["FmuComponent", "FmuState", "read_description"]
