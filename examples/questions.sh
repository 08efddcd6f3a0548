#!/bin/sh
# The runs behind docs/results/: the paper's figures under 3 master seeds (300,000
# steps, 30 runs each: 90 runs per arm) and the open questions of examples/questions.sign.
# Then: python examples/questions_report.py (tables and figures into docs/results/).
# Usage: sh examples/questions.sh   (OUT=results/stats by default; about 20 minutes on 2 cores)
set -e
OUT=${OUT:-results/stats}
REPS=${REPS:-3}
semiotics run examples/paper.sign --experiment fig4 --experiment fig5 --experiment fig6 \
    --replicate "$REPS" --out "$OUT/replicated" -q
semiotics run examples/meaning.sign --replicate "$REPS" --out "$OUT/meaning" -q
semiotics run examples/questions.sign --experiment init_uniform --experiment init_zeros --experiment init_high \
    --experiment qlearning_argmax --experiment sarsa_argmax --experiment qlearning_softmax \
    --experiment sarsa_softmax --experiment mask_none --experiment mask_source --experiment mask_target \
    --experiment mask_both --out "$OUT/questions" -q
semiotics sweep examples/questions.sign --experiment horizon \
    --grid experiment.horizon.steps=10000,30000,100000,300000 --set experiment.horizon.source_steps=300000 \
    --out "$OUT/horizon" -q
semiotics sweep examples/questions.sign --experiment init_uniform \
    --grid learner.greedy.gamma=0.5,0.9,0.99 --out "$OUT/gamma" -q
# Teams under 3 master seeds (65 and the two that --replicate 3 draws from it), into the replicate layout
# OUT/teams_rep/NAME/rep_K/NAME/ that semiotics compare pools (--replicate pools transfer experiments only).
K=0
for SEED in 65 4334620601588921213 3263811424109866550; do
    for E in team2 team2_s1000 team2_s10000 team3 team3_s1000 team3_s10000 team4 team4_s1000 team4_s10000; do
        semiotics team examples/questions_teams.sign --experiment "$E" --seed "$SEED" --out "$OUT/teams_rep/$E/rep_$K" --jobs 2 -q
    done
    K=$((K + 1))
done
semiotics run examples/questions.sign --experiment rules_default --experiment rules_m01 --experiment rules_m10 \
    --experiment rules_s100 --experiment rules_s10000 --replicate "$REPS" --out "$OUT/rules_rep" --jobs 2 -q
semiotics run examples/paper.sign --experiment fig4_shared --experiment fig5_aggregate \
    --replicate "$REPS" --out "$OUT/replicated" --jobs 2 -q
semiotics run examples/experience.sign --experiment fig4_average --experiment fig4_rules_1 --experiment fig4_rules_3 \
    --experiment fig4_rules_10 --experiment fig4_rules_20 --replicate "$REPS" --out "$OUT/experience_rep" --jobs 2 -q
