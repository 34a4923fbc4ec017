"""Studies: a whole chain (material, vehicle, control, roads) described in one TOML file and run with
caching by content. See :mod:`msrubber.study.spec` for the file and :mod:`msrubber.study.pipeline`
for the stages."""

from .spec import GAINS, ROAD_KINDS, RoadSpec, Study, StudyError, load_study, paper_study_text, parse_study, study_template

__all__ = ["Study", "RoadSpec", "StudyError", "load_study", "parse_study", "study_template", "paper_study_text",
           "ROAD_KINDS", "GAINS"]
