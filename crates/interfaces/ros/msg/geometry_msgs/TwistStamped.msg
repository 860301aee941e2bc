Header header
Twist twist
