# IPAnema 2 (Fraunhofer IPA) from CASPR's model files (params/caspr/models/IPAnema_2, cable set 'original',
# the default; the other is IROS_CASPR_2016) on CASPR's own trajectory traj_y_up_slow, with the paper's
# controller and tracker. File paths are relative to the folder of this file (docs/caspr.md).
case:
  name: caspr_ipanema2                        # case identifier (string)
  robot: caspr/models/IPAnema_2               # CASPR model folder NAME/ (NAME_bodies.xml, NAME_cables.xml)
  cable_set: original                         # CASPR cable set (optional; default: the file's default_cable_set)
  controller: controller.yaml                 # controller file (the paper's gains)
  trajectory: trajectory_caspr_ipanema2.yaml  # trajectory and initial-state file (kind: caspr)
  tracker: tracker.yaml                       # tracker settings file
