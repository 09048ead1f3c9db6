# CMU 31-joint BVH skeleton (CMU's names) on the Kinect/OpenNI 15-joint skeleton of SBU.
# A target joint is one source joint or the mean of a list of them. Choices (rest pose of the
# CMU files, SBU's median bone lengths in brackets):
# - neck: the thorax/lowerneck joint, at the shoulder line as OpenNI's neck is;
# - torso: midway between the pelvis (hip) and the spine joint (upperback), which splits the
#   neck-to-hips distance about evenly, as SBU's torso does (0.22 m / 0.24 m);
# - hand: the palm, midway between the wrist and the finger base (OpenNI's hand joint);
# - foot: the ankle (SBU's knee-foot bone, 0.42 m, is the shank's length);
# - hips, knees, shoulders, elbows: the joints themselves (lfemur is the hip joint, ltibia the
#   knee, lhumerus the shoulder, lradius the elbow). l_ and r_ are the person's own left and
#   right in both (checked on SBU: up x (r_hip - l_hip) points at the partner).
source: cmu31_amc
target: kinect15
joints:
  head: head
  neck: lowerneck
  torso: [hip, upperback]
  l_shoulder: lhumerus
  l_elbow: lradius
  l_hand: [lwrist, lfingers]
  r_shoulder: rhumerus
  r_elbow: rradius
  r_hand: [rwrist, rfingers]
  l_hip: lfemur
  l_knee: ltibia
  l_foot: lfoot
  r_hip: rfemur
  r_knee: rtibia
  r_foot: rfoot
