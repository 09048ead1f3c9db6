# Kinect v2 (Kinect for Windows SDK 2.0) 25-joint body, as in NTU RGB+D / NTU RGB+D 120.
# Joint names and order are the SDK's JointType enumeration (0 SpineBase ... 24 ThumbRight);
# NTU's skeleton files list the joints in this order (numbered 1-25). Camera space: metres,
# +Y up, +Z away from the sensor. Left/right are the person's own (the SDK does not mirror).
name: kinect25
joints: [SpineBase, SpineMid, Neck, Head,
         ShoulderLeft, ElbowLeft, WristLeft, HandLeft,
         ShoulderRight, ElbowRight, WristRight, HandRight,
         HipLeft, KneeLeft, AnkleLeft, FootLeft,
         HipRight, KneeRight, AnkleRight, FootRight,
         SpineShoulder, HandTipLeft, ThumbLeft, HandTipRight, ThumbRight]
# parent -> child: the SDK's 24 bones, directed away from SpineBase; named "parent-child"
bones:
  - [SpineShoulder, Neck]
  - [Neck, Head]
  - [SpineBase, SpineMid]
  - [SpineMid, SpineShoulder]
  - [SpineShoulder, ShoulderLeft]
  - [SpineShoulder, ShoulderRight]
  - [SpineBase, HipLeft]
  - [SpineBase, HipRight]
  - [ShoulderLeft, ElbowLeft]
  - [ElbowLeft, WristLeft]
  - [WristLeft, HandLeft]
  - [HandLeft, HandTipLeft]
  - [WristLeft, ThumbLeft]
  - [ShoulderRight, ElbowRight]
  - [ElbowRight, WristRight]
  - [WristRight, HandRight]
  - [HandRight, HandTipRight]
  - [WristRight, ThumbRight]
  - [HipLeft, KneeLeft]
  - [KneeLeft, AnkleLeft]
  - [AnkleLeft, FootLeft]
  - [HipRight, KneeRight]
  - [KneeRight, AnkleRight]
  - [AnkleRight, FootRight]
limbs:
  head: [SpineShoulder-Neck, Neck-Head]
  torso: [SpineBase-SpineMid, SpineMid-SpineShoulder, SpineShoulder-ShoulderLeft,
          SpineShoulder-ShoulderRight, SpineBase-HipLeft, SpineBase-HipRight]
  l_arm: [ShoulderLeft-ElbowLeft, ElbowLeft-WristLeft, WristLeft-HandLeft, HandLeft-HandTipLeft,
          WristLeft-ThumbLeft]
  r_arm: [ShoulderRight-ElbowRight, ElbowRight-WristRight, WristRight-HandRight,
          HandRight-HandTipRight, WristRight-ThumbRight]
  l_leg: [HipLeft-KneeLeft, KneeLeft-AnkleLeft, AnkleLeft-FootLeft]
  r_leg: [HipRight-KneeRight, KneeRight-AnkleRight, AnkleRight-FootRight]
# the root is the midpoint of the hips (as for kinect15)
root: [HipLeft, HipRight]
facing: [HipLeft, HipRight]
vertical: +Y
