# The CMU two-person BVH takes of ../shared/data/cmu_pairs as a dataset of kind bvh (see the
# README, "Your own captures"). Use it as a second config file, which also switches off the
# synthetic default:
#   snakemake --cores 2 --configfile config/config.yaml config/cmu_pairs.yaml
datasets:
  synthetic:
    enabled: false
  cmu:
    kind: bvh
    root: ../shared/data/cmu_pairs
    # two conventions: MotionBuilder-style names (19_01, 20_11, 21_11, 22_07, 23_07) and CMU's
    # own amc2bvh names (18_01); each file gets the first topology whose joints it has
    topology: [cmu31_mb, cmu31_amc]
    map_to: kinect15          # compare with SBU's skeleton
    units: cmu                # 1 CMU unit = 1/0.45 inch = 5.644 cm
    drop_frames: [0]          # the MotionBuilder-style files start with an inserted T-pose
    fps_out: 15               # SBU's rate (the takes are 120 fps)
    files:
      # CMU's amc2bvh conversion states Frame Time 0.033333 (30 fps) but holds the same 303
      # frames as its 120 fps partner 19_01; it has no T-pose, so its frame k is 19_01's k+1
      18_01.bvh: {fps: 120, drop_frames: []}
    sequences:
      - {sequence: handshake, group: s18s19, label: handshake,
         file_A: 18_01.bvh, participant_A: s18, file_B: 19_01.bvh, participant_B: s19}
      - {sequence: high_five, group: s20s21, label: high_five,
         file_A: 20_11.bvh, participant_A: s20, file_B: 21_11.bvh, participant_B: s21}
      - {sequence: comforting, group: s22s23, label: comforting,
         file_A: 22_07.bvh, participant_A: s22, file_B: 23_07.bvh, participant_B: s23}
