"""The formats the control layer consumes, for `arbench schemas`."""
from skills.atomic.spec import AtomicSkillSpec
from skills.composed.spec import ComposedSkillSpec
from skills.contact import ContactParams
from skills.scenario import Scenario
from skills.world import WorldModel

SCHEMAS = {
    "atomic-skill.schema.json": AtomicSkillSpec,
    "composed-skill.schema.json": ComposedSkillSpec,
    "contact-params.schema.json": ContactParams,
    "scenario.schema.json": Scenario,
    "world.schema.json": WorldModel,
}
