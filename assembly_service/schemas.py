"""JSON Schemas generated from this layer's formats (see `arbench schemas`)."""
from pydantic import BaseModel

from assembly_service.campaigns.record import TrialRecord
from assembly_service.campaigns.spec import CampaignSpec
from assembly_service.campaigns.tuning import TuningSpec
from assembly_service.package.models import AssemblyPackage
from assembly_service.planning import CellConfig, LiaisonGraph, Plan, PrecedenceGraph, SkillSelectionRules

SCHEMAS: dict[str, type[BaseModel]] = {
    "assembly.schema.json": AssemblyPackage,
    "plan.schema.json": Plan,
    "cell.schema.json": CellConfig,
    "skill-selection-rules.schema.json": SkillSelectionRules,
    "liaison-graph.schema.json": LiaisonGraph,
    "precedence-graph.schema.json": PrecedenceGraph,
    "campaign.schema.json": CampaignSpec,
    "campaign-trial.schema.json": TrialRecord,
    "tuning.schema.json": TuningSpec,
}
