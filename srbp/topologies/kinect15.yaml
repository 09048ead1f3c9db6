# Kinect (OpenNI/NiTE) 15-joint skeleton, as in the SBU Kinect Interaction dataset.
name: kinect15
joints: [head, neck, torso, l_shoulder, l_elbow, l_hand, r_shoulder, r_elbow, r_hand,
         l_hip, l_knee, l_foot, r_hip, r_knee, r_foot]
# parent -> child; a bone is named "parent-child"
bones:
  - [neck, head]
  - [neck, torso]
  - [neck, l_shoulder]
  - [l_shoulder, l_elbow]
  - [l_elbow, l_hand]
  - [neck, r_shoulder]
  - [r_shoulder, r_elbow]
  - [r_elbow, r_hand]
  - [torso, l_hip]
  - [l_hip, l_knee]
  - [l_knee, l_foot]
  - [torso, r_hip]
  - [r_hip, r_knee]
  - [r_knee, r_foot]
limbs:
  head: [neck-head]
  torso: [neck-torso, neck-l_shoulder, neck-r_shoulder, torso-l_hip, torso-r_hip]
  l_arm: [l_shoulder-l_elbow, l_elbow-l_hand]
  r_arm: [r_shoulder-r_elbow, r_elbow-r_hand]
  l_leg: [l_hip-l_knee, l_knee-l_foot]
  r_leg: [r_hip-r_knee, r_knee-r_foot]
# the root is the mean of these joints (midpoint of the hips)
root: [l_hip, r_hip]
# facing direction: the horizontal part of the vector from the first to the second joint is
# turned to +X when the root's rotation about the vertical axis is removed
facing: [l_hip, r_hip]
vertical: +Y
