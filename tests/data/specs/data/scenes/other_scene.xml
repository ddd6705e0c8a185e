<!-- Stand-in for the real scene in the spec loader tests, which only check that the file exists. -->
<mujoco model="spec_test_stand_in"/>
