# The paper's §5 protocol in simulation (issue 7): a new random paper11 pile per trial, run to
# exhaustion, for each variant on the same seeded piles (pile k's seed depends on bench.seed
# and k only):
#   pilegrasp bench --config configs/bench_paper.yaml --piles 50 --seed 1 --out DIR --jobs 2
# Variants are lists of KEY.PATH=VALUE overrides on top of sim_paper.yaml.
extends: sim_paper.yaml
bench:
  piles: 50
  seed: 1
  variants:
    # The paper's index (the base config: equilibrium robustness, wrench box in the grasp frame).
    equilibrium_robustness: []
    net_force: ["pipeline.index={plugin: net_force}"]
    scaling_factor: ["pipeline.index={plugin: scaling_factor, params: {wrench_box_frame: grasp}}"]
    ferrari_canny: ["pipeline.index={plugin: ferrari_canny}"]
    # The paper's segmentation (colour + depth watershed) in place of the depth clusters.
    paper_watershed: ["pipeline.segmenter={plugin: table_watershed}"]
    # Ablations of the paper's three components (watershed off: compare with paper_watershed).
    no_watershed: ["pipeline.segmenter={plugin: table_watershed, params: {watershed: false}}"]
    no_interference: ["pipeline.ranker=null"]
    no_change_detection: ["loop.change_detection=false"]
    # The retry policy on (off by default: on 20 paired piles it did not change success).
    retry_policy: ["loop.failure_memory=4"]
