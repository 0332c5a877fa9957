# The seed paper's optimal per-target plans (Izvestiya RAN, Theory and Control
# Systems, 2022, No. 2, Tables 1 and 2), as transcribed in the project's shared
# specification (shared/spec/paper_tables.yaml, copied here unchanged below
# this comment so the project builds and tests without it). 18 targets of
# convention A1, Q = I, the 1° grid; 101 distinct stand positions in all.
# Used by the tests (the printed weights satisfy our unbiasedness equations;
# our optima match the printed accuracies) and by bench_plan_time (the
# paper's plans as a baseline).
# The seed paper's optimal plans (Tables 1-2), transcribed.
source: seed paper, Tables 1 and 2, convention A1, Q = I, 1-degree grid on [0,360]x[0,360]
layout: 18-vector of MODEL.md section 3, 1-based indices
note: accuracy_printed is the table's value, in units of sigma; sum_abs_weights is computed from the printed weights. With the regressors of MODEL.md, each row's printed weights satisfy sum(w * f) = a to
  1e-6. The epsilon row prints 1.00 although its weights sum to 1.031.
targets:
- name: kappa
  a:
    1: 1.0
  accuracy_printed: 1.0
  sum_abs_weights: 1.000611
  plan:
  - alpha: 87
    beta: 178
    group: 1
    weight: 0.113004
  - alpha: 89
    beta: 2
    group: 1
    weight: -0.153208
  - alpha: 120
    beta: 182
    group: 1
    weight: 0.091198
  - alpha: 124
    beta: 2
    group: 1
    weight: -0.066789
  - alpha: 279
    beta: 2
    group: 1
    weight: -0.079964
  - alpha: 288
    beta: 182
    group: 1
    weight: 0.219288
  - alpha: 294
    beta: 358
    group: 1
    weight: -0.123528
  - alpha: 56
    beta: 88
    group: 2
    weight: 0.000111
  - alpha: 122
    beta: 88
    group: 2
    weight: 0.044698
  - alpha: 124
    beta: 268
    group: 2
    weight: -0.038232
  - alpha: 260
    beta: 268
    group: 2
    weight: -0.038584
  - alpha: 262
    beta: 88
    group: 2
    weight: 0.032007
- name: dalpha_minus_alpha_star
  a:
    2: 1.0
  accuracy_printed: 1.0
  sum_abs_weights: 1.00061
  plan:
  - alpha: 92
    beta: 45
    group: 3
    weight: 0.500305
  - alpha: 268
    beta: 225
    group: 3
    weight: -0.500305
- name: epsilon
  a:
    3: 1.0
  accuracy_printed: 1.0
  sum_abs_weights: 1.031092
  plan:
  - alpha: 10
    beta: 170
    group: 1
    weight: 0.257773
  - alpha: 170
    beta: 190
    group: 1
    weight: -0.257773
  - alpha: 190
    beta: 10
    group: 1
    weight: 0.257773
  - alpha: 350
    beta: 350
    group: 1
    weight: -0.257773
- name: U11_plus
  a:
    4: 1.0
  accuracy_printed: 2.05
  sum_abs_weights: 2.054937
  plan:
  - alpha: 2
    beta: 310
    group: 1
    weight: -0.256867
  - alpha: 90
    beta: 270
    group: 1
    weight: 0.027469
  - alpha: 178
    beta: 230
    group: 1
    weight: -0.256867
  - alpha: 182
    beta: 50
    group: 1
    weight: -0.256867
  - alpha: 270
    beta: 270
    group: 1
    weight: 1.0
  - alpha: 358
    beta: 130
    group: 1
    weight: -0.256867
- name: U11_minus
  a:
    5: 1.0
  accuracy_printed: 2.05
  sum_abs_weights: 2.054936
  plan:
  - alpha: 182
    beta: 130
    group: 1
    weight: 0.256867
  - alpha: 182
    beta: 310
    group: 1
    weight: 0.256867
  - alpha: 270
    beta: 90
    group: 1
    weight: -1.013734
  - alpha: 270
    beta: 270
    group: 1
    weight: -0.013734
  - alpha: 358
    beta: 50
    group: 1
    weight: 0.256867
  - alpha: 358
    beta: 230
    group: 1
    weight: 0.256867
- name: U22_plus
  a:
    9: 1.0
  accuracy_printed: 2.05
  sum_abs_weights: 2.054937
  plan:
  - alpha: 182
    beta: 40
    group: 2
    weight: -0.256867
  - alpha: 182
    beta: 320
    group: 2
    weight: -0.256867
  - alpha: 270
    beta: 180
    group: 2
    weight: 1.0
  - alpha: 270
    beta: 360
    group: 2
    weight: 0.027469
  - alpha: 358
    beta: 40
    group: 2
    weight: -0.256867
  - alpha: 358
    beta: 320
    group: 2
    weight: -0.256867
- name: U22_minus
  a:
    10: 1.0
  accuracy_printed: 2.05
  sum_abs_weights: 2.054937
  plan:
  - alpha: 182
    beta: 140
    group: 2
    weight: 0.256867
  - alpha: 182
    beta: 220
    group: 2
    weight: 0.256867
  - alpha: 270
    beta: 180
    group: 2
    weight: -0.027469
  - alpha: 270
    beta: 360
    group: 2
    weight: -1.0
  - alpha: 358
    beta: 140
    group: 2
    weight: 0.256867
  - alpha: 358
    beta: 220
    group: 2
    weight: 0.256867
- name: U33_plus
  a:
    14: 1.0
  accuracy_printed: 2.07
  sum_abs_weights: 2.072324
  plan:
  - alpha: 92
    beta: 53
    group: 3
    weight: -0.447556
  - alpha: 92
    beta: 225
    group: 3
    weight: -0.070525
  - alpha: 180
    beta: 277
    group: 3
    weight: 0.036162
  - alpha: 268
    beta: 1
    group: 3
    weight: -0.214207
  - alpha: 268
    beta: 89
    group: 3
    weight: -0.303874
  - alpha: 360
    beta: 2
    group: 3
    weight: 1.0
- name: U33_minus
  a:
    15: 1.0
  accuracy_printed: 2.07
  sum_abs_weights: 2.072323
  plan:
  - alpha: 88
    beta: 45
    group: 3
    weight: 0.436524
  - alpha: 88
    beta: 200
    group: 3
    weight: 0.081556
  - alpha: 180
    beta: 5
    group: 3
    weight: -1.0
  - alpha: 272
    beta: 19
    group: 3
    weight: 0.327419
  - alpha: 272
    beta: 114
    group: 3
    weight: 0.190662
  - alpha: 360
    beta: 274
    group: 3
    weight: -0.036162
- name: Gamma21
  a:
    6: 1.0
    8: 1.0
  accuracy_printed: 2.0
  sum_abs_weights: 2.001218
  plan:
  - alpha: 90
    beta: 178
    group: 1
    weight: -0.500305
  - alpha: 270
    beta: 182
    group: 1
    weight: 0.500305
  - alpha: 90
    beta: 88
    group: 2
    weight: 0.250152
  - alpha: 90
    beta: 272
    group: 2
    weight: -0.250152
  - alpha: 270
    beta: 88
    group: 2
    weight: -0.250152
  - alpha: 270
    beta: 272
    group: 2
    weight: 0.250152
- name: Gamma31
  a:
    7: 1.0
    12: 1.0
  accuracy_printed: 2.0
  sum_abs_weights: 2.001219
  plan:
  - alpha: 2
    beta: 68
    group: 1
    weight: 0.03644
  - alpha: 2
    beta: 251
    group: 1
    weight: 0.041929
  - alpha: 182
    beta: 50
    group: 1
    weight: -0.051752
  - alpha: 182
    beta: 245
    group: 1
    weight: -0.078714
  - alpha: 182
    beta: 270
    group: 1
    weight: -0.369839
  - alpha: 358
    beta: 263
    group: 1
    weight: 0.343043
  - alpha: 358
    beta: 302
    group: 1
    weight: 0.078892
  - alpha: 88
    beta: 270
    group: 3
    weight: -0.407391
  - alpha: 92
    beta: 90
    group: 3
    weight: 0.092914
  - alpha: 92
    beta: 270
    group: 3
    weight: -0.092914
  - alpha: 272
    beta: 270
    group: 3
    weight: 0.407391
- name: Gamma32
  a:
    11: 1.0
    13: 1.0
  accuracy_printed: 2.0
  sum_abs_weights: 2.001219
  plan:
  - alpha: 2
    beta: 13
    group: 2
    weight: 0.020308
  - alpha: 2
    beta: 166
    group: 2
    weight: 0.125096
  - alpha: 2
    beta: 179
    group: 2
    weight: 0.275617
  - alpha: 178
    beta: 15
    group: 2
    weight: -0.006597
  - alpha: 178
    beta: 153
    group: 2
    weight: -0.099269
  - alpha: 178
    beta: 332
    group: 2
    weight: -0.015193
  - alpha: 182
    beta: 354
    group: 2
    weight: -0.379245
  - alpha: 358
    beta: 330
    group: 2
    weight: 0.079284
  - alpha: 272
    beta: 180
    group: 3
    weight: 0.500305
  - alpha: 272
    beta: 360
    group: 3
    weight: -0.500305
- name: theta3
  a:
    8: 1.0
  accuracy_printed: 1.0
  sum_abs_weights: 1.00061
  plan:
  - alpha: 90
    beta: 178
    group: 1
    weight: -0.500305
  - alpha: 270
    beta: 182
    group: 1
    weight: 0.500305
- name: theta2
  a:
    12: -1.0
  accuracy_printed: 1.0
  sum_abs_weights: 1.00061
  plan:
  - alpha: 2
    beta: 56
    group: 1
    weight: -0.011289
  - alpha: 2
    beta: 233
    group: 1
    weight: -0.097459
  - alpha: 178
    beta: 90
    group: 1
    weight: 0.302084
  - alpha: 178
    beta: 124
    group: 1
    weight: 0.093598
  - alpha: 182
    beta: 55
    group: 1
    weight: 0.095018
  - alpha: 182
    beta: 257
    group: 1
    weight: 0.009606
  - alpha: 358
    beta: 268
    group: 1
    weight: -0.230376
  - alpha: 358
    beta: 292
    group: 1
    weight: -0.16118
- name: theta1
  a:
    13: 1.0
  accuracy_printed: 1.0
  sum_abs_weights: 1.000611
  plan:
  - alpha: 2
    beta: 194
    group: 2
    weight: 0.053382
  - alpha: 2
    beta: 350
    group: 2
    weight: 0.062675
  - alpha: 178
    beta: 177
    group: 2
    weight: -0.215213
  - alpha: 178
    beta: 193
    group: 2
    weight: -0.15586
  - alpha: 182
    beta: 146
    group: 2
    weight: -0.074451
  - alpha: 182
    beta: 341
    group: 2
    weight: -0.054781
  - alpha: 358
    beta: 14
    group: 2
    weight: 0.277628
  - alpha: 358
    beta: 336
    group: 2
    weight: 0.106621
- name: w1
  a:
    16: 1.0
  accuracy_printed: 1.05
  sum_abs_weights: 1.054936
  plan:
  - alpha: 2
    beta: 230
    group: 1
    weight: 0.256867
  - alpha: 178
    beta: 310
    group: 1
    weight: 0.256867
  - alpha: 182
    beta: 230
    group: 1
    weight: 0.256867
  - alpha: 270
    beta: 90
    group: 1
    weight: -0.013734
  - alpha: 270
    beta: 270
    group: 1
    weight: -0.013734
  - alpha: 358
    beta: 310
    group: 1
    weight: 0.256867
- name: w2
  a:
    17: 1.0
  accuracy_printed: 1.05
  sum_abs_weights: 1.054936
  plan:
  - alpha: 182
    beta: 140
    group: 2
    weight: 0.256867
  - alpha: 182
    beta: 320
    group: 2
    weight: 0.256867
  - alpha: 270
    beta: 180
    group: 2
    weight: -0.013734
  - alpha: 270
    beta: 360
    group: 2
    weight: -0.013734
  - alpha: 358
    beta: 140
    group: 2
    weight: 0.256867
  - alpha: 358
    beta: 320
    group: 2
    weight: 0.256867
- name: w3
  a:
    18: 1.0
  accuracy_printed: 1.07
  sum_abs_weights: 1.072324
  plan:
  - alpha: 88
    beta: 84
    group: 3
    weight: 0.061464
  - alpha: 92
    beta: 161
    group: 3
    weight: 0.456617
  - alpha: 180
    beta: 5
    group: 3
    weight: -0.015936
  - alpha: 272
    beta: 153
    group: 3
    weight: 0.495707
  - alpha: 272
    beta: 317
    group: 3
    weight: 0.022374
  - alpha: 360
    beta: 274
    group: 3
    weight: -0.020226
