"""Contact models: pure jitted pair laws declared once (``model``), a registry that everything
else derives from (``registry``) and the compiled loop generated for the registered set
(``generate``)."""

from lubdem.contact.model import ContactModel, LawResult, PairContext, Parameter
from lubdem.contact.registry import get, models, names, register

__all__ = ["ContactModel", "LawResult", "PairContext", "Parameter", "get", "models", "names",
           "register"]
