# CoGiRo from CASPR's model files (params/caspr/models/CoGiRo: CoGiRo_bodies.xml, CoGiRo_cables.xml,
# default cable set) on CASPR's own trajectory general_1, with the paper's controller and tracker.
# File paths are relative to the folder of this file; robot: names a CASPR model folder (docs/caspr.md).
case:
  name: caspr_cogiro                      # case identifier (string)
  robot: caspr/models/CoGiRo              # CASPR model folder NAME/ (NAME_bodies.xml, NAME_cables.xml)
  controller: controller.yaml             # controller file (the paper's gains)
  trajectory: trajectory_caspr_cogiro.yaml  # trajectory and initial-state file (kind: caspr)
  tracker: tracker.yaml                   # tracker settings file
