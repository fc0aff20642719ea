camera_matrix: [277.1, 0, 161.3
  image_width: 320 }}
	"unterminated
