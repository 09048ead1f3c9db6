# CMU Graphics Lab mocap skeleton, 31 BVH joints, MotionBuilder-style names (the 2010
# "MotionBuilder-friendly" BVH conversion of the CMU database, e.g. 19_01, 20_11, 21_11, 22_07,
# 23_07.bvh of ../shared/data/cmu_pairs). The same skeleton with CMU's own names is cmu31_amc
# (one joint for one joint, same order, same hierarchy). The names are MotionBuilder's, not
# anatomy's: LeftShoulder is the clavicle (it starts at Spine1), LeftArm the shoulder joint,
# LeftHand the wrist, LeftFingerBase sits on LeftHand, LeftHandIndex1 is the finger base.
#
# BVH hierarchy (parent > child):
#   Hips (ROOT) > LHipJoint > LeftUpLeg > LeftLeg > LeftFoot > LeftToeBase (right alike)
#   Hips > LowerBack > Spine > Spine1 > Neck > Neck1 > Head
#   Spine1 > LeftShoulder > LeftArm > LeftForeArm > LeftHand > LeftFingerBase > LeftHandIndex1;
#   LeftHand > LThumb (right arm alike)
# Ten of these links have a zero OFFSET in the files, so the child always sits on its parent:
# Hips-LHipJoint, Hips-RHipJoint, Hips-LowerBack, Spine1-Neck, Spine1-LeftShoulder,
# Spine1-RightShoulder, LeftHand-LeftFingerBase, LeftHand-LThumb, RightHand-RightFingerBase,
# RightHand-RThumb. A bone of length zero has no direction (RP would be NaN), so they are not
# bones here; the other 20 links are. The thumbs (and the End Sites) have no bone.
name: cmu31_mb
joints: [Hips, LHipJoint, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase,
         RHipJoint, RightUpLeg, RightLeg, RightFoot, RightToeBase,
         LowerBack, Spine, Spine1, Neck, Neck1, Head,
         LeftShoulder, LeftArm, LeftForeArm, LeftHand, LeftFingerBase, LeftHandIndex1, LThumb,
         RightShoulder, RightArm, RightForeArm, RightHand, RightFingerBase, RightHandIndex1,
         RThumb]
# parent -> child (BVH links of non-zero length); a bone is named "parent-child"
bones:
  - [Neck, Neck1]
  - [Neck1, Head]
  - [LowerBack, Spine]
  - [Spine, Spine1]
  - [LeftShoulder, LeftArm]
  - [RightShoulder, RightArm]
  - [LHipJoint, LeftUpLeg]
  - [RHipJoint, RightUpLeg]
  - [LeftArm, LeftForeArm]
  - [LeftForeArm, LeftHand]
  - [LeftFingerBase, LeftHandIndex1]
  - [RightArm, RightForeArm]
  - [RightForeArm, RightHand]
  - [RightFingerBase, RightHandIndex1]
  - [LeftUpLeg, LeftLeg]
  - [LeftLeg, LeftFoot]
  - [LeftFoot, LeftToeBase]
  - [RightUpLeg, RightLeg]
  - [RightLeg, RightFoot]
  - [RightFoot, RightToeBase]
limbs:
  head: [Neck-Neck1, Neck1-Head]
  torso: [LowerBack-Spine, Spine-Spine1, LeftShoulder-LeftArm, RightShoulder-RightArm,
          LHipJoint-LeftUpLeg, RHipJoint-RightUpLeg]
  l_arm: [LeftArm-LeftForeArm, LeftForeArm-LeftHand, LeftFingerBase-LeftHandIndex1]
  r_arm: [RightArm-RightForeArm, RightForeArm-RightHand, RightFingerBase-RightHandIndex1]
  l_leg: [LeftUpLeg-LeftLeg, LeftLeg-LeftFoot, LeftFoot-LeftToeBase]
  r_leg: [RightUpLeg-RightLeg, RightLeg-RightFoot, RightFoot-RightToeBase]
# the root is the BVH root joint (the pelvis)
root: [Hips]
# lateral axis: left hip joint -> right hip joint (turned to +X by RP)
facing: [LeftUpLeg, RightUpLeg]
vertical: +Y
