# CMU Graphics Lab mocap skeleton, 31 BVH joints, CMU's own joint names (the ASF bone names, as
# CMU's amc2bvh conversion writes them, e.g. 18_01.bvh of ../shared/data/cmu_pairs).
# The same skeleton with MotionBuilder-style names is cmu31_mb (one joint for one joint, same
# order, same hierarchy).
#
# A BVH joint sits at the start of the ASF bone of its name. BVH hierarchy (parent > child):
#   hip (ROOT) > lhipjoint > lfemur > ltibia > lfoot > ltoes (right leg alike)
#   hip > lowerback > upperback > thorax > lowerneck > upperneck > head
#   thorax > lclavicle > lhumerus > lradius > lwrist > lhand > lfingers;  lwrist > lthumb
#   (right arm alike)
# Ten of these links have a zero OFFSET in the files, so the child always sits on its parent
# (a rotation keeps a zero vector zero): hip-lhipjoint, hip-rhipjoint, hip-lowerback,
# thorax-lowerneck, thorax-lclavicle, thorax-rclavicle, lwrist-lhand, lwrist-lthumb,
# rwrist-rhand, rwrist-rthumb. A bone of length zero has no direction (RP would be NaN and SRBP
# would sample a point on the joint), so they are not bones here; the other 20 links are, with
# their BVH names. The thumbs (and the End Sites: toe tips, head top, finger tips) have no bone.
name: cmu31_amc
joints: [hip, lhipjoint, lfemur, ltibia, lfoot, ltoes,
         rhipjoint, rfemur, rtibia, rfoot, rtoes,
         lowerback, upperback, thorax, lowerneck, upperneck, head,
         lclavicle, lhumerus, lradius, lwrist, lhand, lfingers, lthumb,
         rclavicle, rhumerus, rradius, rwrist, rhand, rfingers, rthumb]
# parent -> child (BVH links of non-zero length); a bone is named "parent-child"
bones:
  - [lowerneck, upperneck]
  - [upperneck, head]
  - [lowerback, upperback]
  - [upperback, thorax]
  - [lclavicle, lhumerus]
  - [rclavicle, rhumerus]
  - [lhipjoint, lfemur]
  - [rhipjoint, rfemur]
  - [lhumerus, lradius]
  - [lradius, lwrist]
  - [lhand, lfingers]
  - [rhumerus, rradius]
  - [rradius, rwrist]
  - [rhand, rfingers]
  - [lfemur, ltibia]
  - [ltibia, lfoot]
  - [lfoot, ltoes]
  - [rfemur, rtibia]
  - [rtibia, rfoot]
  - [rfoot, rtoes]
limbs:
  head: [lowerneck-upperneck, upperneck-head]
  torso: [lowerback-upperback, upperback-thorax, lclavicle-lhumerus, rclavicle-rhumerus,
          lhipjoint-lfemur, rhipjoint-rfemur]
  l_arm: [lhumerus-lradius, lradius-lwrist, lhand-lfingers]
  r_arm: [rhumerus-rradius, rradius-rwrist, rhand-rfingers]
  l_leg: [lfemur-ltibia, ltibia-lfoot, lfoot-ltoes]
  r_leg: [rfemur-rtibia, rtibia-rfoot, rfoot-rtoes]
# the root is the BVH root joint (the pelvis)
root: [hip]
# lateral axis: left hip joint -> right hip joint (turned to +X by RP)
facing: [lfemur, rfemur]
vertical: +Y
