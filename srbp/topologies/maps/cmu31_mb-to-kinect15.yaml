# CMU 31-joint BVH skeleton (MotionBuilder-style names) on the Kinect/OpenNI 15-joint skeleton
# of SBU; the same choices as cmu31_amc-to-kinect15 (see there), joint for joint:
# MotionBuilder's LeftArm is the shoulder joint, LeftForeArm the elbow, LeftHand the wrist,
# LeftHandIndex1 the finger base, LeftUpLeg the hip joint, LeftLeg the knee, LeftFoot the ankle,
# Neck (on Spine1) the base of the neck, Spine the spine joint.
source: cmu31_mb
target: kinect15
joints:
  head: Head
  neck: Neck
  torso: [Hips, Spine]
  l_shoulder: LeftArm
  l_elbow: LeftForeArm
  l_hand: [LeftHand, LeftHandIndex1]
  r_shoulder: RightArm
  r_elbow: RightForeArm
  r_hand: [RightHand, RightHandIndex1]
  l_hip: LeftUpLeg
  l_knee: LeftLeg
  l_foot: LeftFoot
  r_hip: RightUpLeg
  r_knee: RightLeg
  r_foot: RightFoot
