camera: {width: !!str 320}
