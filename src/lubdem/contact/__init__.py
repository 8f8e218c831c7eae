"""Contact models: pure jitted pair laws, a dispatcher and a registry of their parameters."""

from lubdem.contact.dispatch import HIST_SIZE, pair_law
from lubdem.contact.registry import ContactModel, get, names, register

__all__ = ["HIST_SIZE", "ContactModel", "get", "names", "pair_law", "register"]
