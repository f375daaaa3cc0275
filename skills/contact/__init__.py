"""The contact model and the F/T sensor of the simulated cell.

    from skills.contact import (ContactModel, ContactParams, MaterialPair, FTSensor, PegInHole,
                                ScrewThread, ContactResult)
"""
from .exceptions import ContactError
from .model import ContactModel
from .params import ContactParams, MaterialPair, PairCoefficients
from .peg_hole import PegInHole
from .result import Contact, ContactResult
from .sensor import FTSensor
from .thread import ScrewThread

__all__ = ["Contact", "ContactError", "ContactModel", "ContactParams", "ContactResult", "FTSensor",
           "MaterialPair", "PairCoefficients", "PegInHole", "ScrewThread"]
