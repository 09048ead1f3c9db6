# Kinect v2 / NTU RGB+D 25-joint body on the Kinect v1 (OpenNI) 15-joint skeleton of SBU.
# - neck: SpineShoulder (OpenNI's neck sits on the shoulder line; Kinect v2's Neck is higher);
# - torso: SpineMid;
# - hand: HandLeft (the palm, as OpenNI's hand);
# - foot: AnkleLeft (SBU's knee-foot bone, 0.42 m, is the shank's length; Kinect v2's FootLeft
#   is on the forefoot).
source: kinect25
target: kinect15
joints:
  head: Head
  neck: SpineShoulder
  torso: SpineMid
  l_shoulder: ShoulderLeft
  l_elbow: ElbowLeft
  l_hand: HandLeft
  r_shoulder: ShoulderRight
  r_elbow: ElbowRight
  r_hand: HandRight
  l_hip: HipLeft
  l_knee: KneeLeft
  l_foot: AnkleLeft
  r_hip: HipRight
  r_knee: KneeRight
  r_foot: AnkleRight
