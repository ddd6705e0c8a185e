# Render-stage tests; the camera model's lens is checked against OpenCV's projectPoints (calib3d).
set(camera_model_DEPS opencv_calib3d)
pvsim_stage_tests(render)
