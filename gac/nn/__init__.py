"""Network pieces shared by the DMC algorithms: network builders (nets), the imitation losses
(losses) and random-shift image augmentation (augment)."""
